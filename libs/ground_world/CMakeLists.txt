# mppi_ground_world: exact 2D geometry of ground-robot worlds (circles, oriented
# boxes, simple polygons, bounds), obstacle files, seeded random forests,
# rasterisation onto a VoxelGrid (nz == 1) and a simulated 2D LiDAR with its
# scan mapper; docs/ground_world.md.
add_library(mppi_ground_world STATIC
  src/shapes.cpp src/world2d.cpp src/obstacle_file.cpp src/forest.cpp src/rasterize.cpp src/lidar.cpp)
add_library(mppi::ground_world ALIAS mppi_ground_world)
target_include_directories(mppi_ground_world PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mppi_ground_world PUBLIC mppi_core mppi_world PRIVATE yaml-cpp)
set_target_properties(mppi_ground_world PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ground_world
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
install(TARGETS mppi_ground_world EXPORT mppiTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(MPPI_BUILD_TESTS)
  add_subdirectory(tests)
endif()
