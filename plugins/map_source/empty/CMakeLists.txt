mppi_add_plugin(mppi_map_source_empty SOURCES empty_map.cpp LIBRARIES fmt::fmt)
