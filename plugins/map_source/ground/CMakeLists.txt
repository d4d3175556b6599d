# ground_world and lidar map sources (ground robots; docs/ground.md "Worlds and maps").
mppi_add_plugin(mppi_map_source_ground SOURCES planar_world.cpp ground_world_source.cpp lidar_source.cpp
                EXPORT_SOURCES plugin.cpp LIBRARIES fmt::fmt mppi_world mppi_ground_world mppi_costmap2d)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_ground_maps SOURCES tests/test_ground_maps.cpp
                LIBRARIES mppi_map_source_ground_objs LABELS maps unit)
endif()
