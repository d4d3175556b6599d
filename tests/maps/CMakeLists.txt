# Voxel grid and map sources (plugins are compiled into the tests directly).
mppi_add_test(test_voxel_grid SOURCES test_voxel_grid.cpp LIBRARIES fmt::fmt LABELS maps unit)
set(MPPI_MAPS_PLUGIN_DIR ${CMAKE_SOURCE_DIR}/plugins/map_source)
mppi_add_test(test_forest
  SOURCES test_forest.cpp ${MPPI_MAPS_PLUGIN_DIR}/forest/forest.cpp ${MPPI_MAPS_PLUGIN_DIR}/forest/cylinder_world.cpp
  LIBRARIES fmt::fmt LABELS maps unit)
target_include_directories(test_forest PRIVATE ${MPPI_MAPS_PLUGIN_DIR}/forest)
