# ground_truth, fov_observer and grid_file map sources.
set(_libs fmt::fmt mppi_world)
if(octomap_FOUND)
  list(APPEND _libs ${OCTOMAP_LIBRARIES})
endif()
mppi_add_plugin(mppi_map_source_basic SOURCES ground_truth.cpp fov_observer.cpp grid_file.cpp octomap_stream.cpp
                EXPORT_SOURCES plugin.cpp LIBRARIES ${_libs})
if(octomap_FOUND)
  target_compile_definitions(mppi_map_source_basic_objs PUBLIC MPPI_MAPS_WITH_OCTOMAP=1)
  target_include_directories(mppi_map_source_basic_objs SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
endif()

if(MPPI_BUILD_TESTS)
  # The three sources (the forest as their world) and the OctoMap reader.
  mppi_add_test(test_map_sources SOURCES tests/test_map_sources.cpp
                LIBRARIES mppi_map_source_basic_objs mppi_map_source_forest_objs LABELS maps unit)
  if(octomap_FOUND)
    # Generator of the committed tests/data/maps/tiny.bt.
    add_executable(mppi_make_tiny_octree tests/make_tiny_octree.cpp)
    target_include_directories(mppi_make_tiny_octree SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
    target_link_libraries(mppi_make_tiny_octree PRIVATE ${OCTOMAP_LIBRARIES})
  endif()
endif()
