# mppi_gridsearch  header-only best-first search (A*, Theta*, sliced searches with a budget)
#                  shared by the 2D costmap planner (libs/costmap2d) and the 3D `guidance`
#                  reference provider.
add_library(mppi_gridsearch INTERFACE)
add_library(mppi::gridsearch ALIAS mppi_gridsearch)
target_include_directories(mppi_gridsearch INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(mppi_gridsearch PROPERTIES EXPORT_NAME gridsearch)
install(TARGETS mppi_gridsearch EXPORT mppiTargets)
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_gridsearch SOURCES tests/test_gridsearch.cpp LIBRARIES mppi_gridsearch LABELS gridsearch unit)
endif()
