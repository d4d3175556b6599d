# mppi_costmap2d tests (mppi_add_test: cmake/MppiTesting.cmake).
mppi_add_test(test_costmap2d SOURCES test_costmap2d.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
mppi_add_test(test_costmap2d_map_io SOURCES test_map_io.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
if(PNG_FOUND)
  target_compile_definitions(test_costmap2d_map_io PRIVATE MPPI_COSTMAP2D_HAS_PNG=1)
  target_include_directories(test_costmap2d_map_io SYSTEM PRIVATE ${PNG_INCLUDE_DIRS})
  target_link_libraries(test_costmap2d_map_io PRIVATE ${PNG_LIBRARIES})
endif()
mppi_add_test(test_costmap2d_inflation SOURCES test_inflation.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
mppi_add_test(test_costmap2d_footprint SOURCES test_footprint.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
mppi_add_test(test_costmap2d_planner SOURCES test_planner.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
mppi_add_test(test_costmap2d_params SOURCES test_params.cpp LIBRARIES mppi_costmap2d LABELS costmap2d unit)
if(MPPI_WITH_CUDA)
  # The lookup header compiled by nvcc and run in a kernel (skips without a device).
  mppi_add_test(test_costmap2d_device SOURCES test_device_costmap.cu LIBRARIES mppi_costmap2d CUDA::cudart
                LABELS costmap2d cuda gpu)
  set_target_properties(test_costmap2d_device PROPERTIES CUDA_RUNTIME_LIBRARY Shared)
endif()
