mppi_add_plugin(mppi_map_forest SOURCES forest.cpp cylinder_world.cpp LIBRARIES fmt::fmt mppi_world)
