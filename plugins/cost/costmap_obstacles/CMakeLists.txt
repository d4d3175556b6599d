# `obstacles`: Nav2 MPPI's ObstaclesCritic on an inflated costmap built from the
# pipeline's map and/or a map_server map (libs/costmap2d), CPU and CUDA.
mppi_add_plugin(mppi_cost_costmap_obstacles SOURCES obstacles.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES obstacles_cuda.cu LIBRARIES mppi::costmap2d mppi::ground_model fmt::fmt)
# Strict float semantics on both sides: the same operations on host and device.
target_compile_options(mppi_cost_costmap_obstacles_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>
                       $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_costmap_obstacles SOURCES tests/test_obstacles.cpp
                LIBRARIES mppi_cost_costmap_obstacles_objs LABELS cost unit)
  if(MPPI_WITH_CUDA)
    # CPU/GPU parity and incremental device upload; skips without a device.
    mppi_add_test(test_costmap_obstacles_cuda SOURCES tests/test_obstacles_cuda.cpp
                  LIBRARIES mppi_cost_costmap_obstacles_objs CUDA::cudart LABELS cost cuda gpu)
  endif()
endif()
