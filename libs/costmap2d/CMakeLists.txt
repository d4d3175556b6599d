# mppi_costmap2d  2D costmaps with Nav2's cell values for ground robots: map_server
#                 maps (YAML + PGM, PNG with libpng), occupancy-grid conversion,
#                 exact-distance inflation, footprints, a grid planner (A*, Theta*)
#                 and a host/device lookup view. Shared by cost plugins, map
#                 sources, references and simulators.
add_library(mppi_costmap2d STATIC
  src/costmap2d.cpp
  src/inflation.cpp
  src/occupancy.cpp
  src/map_io.cpp
  src/footprint.cpp
  src/planner.cpp
  src/params.cpp)
add_library(mppi::costmap2d ALIAS mppi_costmap2d)
target_include_directories(mppi_costmap2d PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mppi_costmap2d PUBLIC mppi_core mppi_gridsearch PRIVATE yaml-cpp)
# PNG map images when libpng is there (libpng-dev); PGM is always read.
find_package(PNG QUIET)
if(PNG_FOUND)
  # The library path, not PNG::PNG: the installed export then needs no
  # find_dependency(PNG) in mppiConfig.cmake (nor does yaml-cpp, a plain name).
  target_include_directories(mppi_costmap2d SYSTEM PRIVATE ${PNG_INCLUDE_DIRS})
  target_link_libraries(mppi_costmap2d PRIVATE ${PNG_LIBRARIES})
  target_compile_definitions(mppi_costmap2d PRIVATE MPPI_COSTMAP2D_HAS_PNG=1)
endif()
message(STATUS "mppi: costmap2d PNG maps ${PNG_FOUND}")
set_target_properties(mppi_costmap2d PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME costmap2d
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
install(TARGETS mppi_costmap2d EXPORT mppiTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(MPPI_BUILD_TESTS)
  add_subdirectory(tests)
endif()
