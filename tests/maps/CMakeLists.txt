# Voxel grid and map sources (plugins are compiled into the tests directly).
mppi_add_test(test_voxel_grid SOURCES test_voxel_grid.cpp LIBRARIES fmt::fmt LABELS maps unit)
set(MPPI_MAPS_PLUGIN_DIR ${CMAKE_SOURCE_DIR}/plugins/map_source)
mppi_add_test(test_forest
  SOURCES test_forest.cpp ${MPPI_MAPS_PLUGIN_DIR}/forest/forest.cpp ${MPPI_MAPS_PLUGIN_DIR}/forest/cylinder_world.cpp
  LIBRARIES fmt::fmt LABELS maps unit)
target_include_directories(test_forest PRIVATE ${MPPI_MAPS_PLUGIN_DIR}/forest)
mppi_add_test(test_map_sources
  SOURCES test_map_sources.cpp
          ${MPPI_MAPS_PLUGIN_DIR}/basic/ground_truth.cpp ${MPPI_MAPS_PLUGIN_DIR}/basic/fov_observer.cpp
          ${MPPI_MAPS_PLUGIN_DIR}/basic/grid_file.cpp
          ${MPPI_MAPS_PLUGIN_DIR}/forest/forest.cpp ${MPPI_MAPS_PLUGIN_DIR}/forest/cylinder_world.cpp
  LIBRARIES fmt::fmt LABELS maps unit)
target_include_directories(test_map_sources PRIVATE ${MPPI_MAPS_PLUGIN_DIR}/basic ${MPPI_MAPS_PLUGIN_DIR}/forest)
if(octomap_FOUND)
  target_compile_definitions(test_map_sources PRIVATE MPPI_MAPS_WITH_OCTOMAP=1)
  target_include_directories(test_map_sources SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(test_map_sources PRIVATE ${OCTOMAP_LIBRARIES})
  # Generator of the committed tests/data/maps/tiny.bt.
  add_executable(mppi_make_tiny_octree make_tiny_octree.cpp)
  target_include_directories(mppi_make_tiny_octree SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(mppi_make_tiny_octree PRIVATE ${OCTOMAP_LIBRARIES})
endif()
