# `forest` map source: the paper's cylinder worlds.
mppi_add_plugin(mppi_map_source_forest SOURCES forest.cpp cylinder_world.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt mppi_world)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_forest SOURCES tests/test_forest.cpp LIBRARIES mppi_map_source_forest_objs LABELS maps unit)
endif()
