# `obstacles`: Nav2 MPPI's ObstaclesCritic on an inflated costmap built from the
# pipeline's map and/or a map_server map (libs/costmap2d), CPU and CUDA.
mppi_add_plugin(mppi_cost_costmap_obstacles SOURCES obstacles.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES obstacles_cuda.cu LIBRARIES mppi::costmap2d mppi::ground_model fmt::fmt)
# Strict float semantics on both sides: the same operations on host and device.
target_compile_options(mppi_cost_costmap_obstacles_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>
                       $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
# The fusable device side of the cost (obstacles_device.cuh, with the headers
# it includes), header-only: a dynamics whose fused rollout evaluates the cost
# inline links this target (the ground dynamics does).
add_library(mppi_costmap_obstacles_device INTERFACE)
add_library(mppi::costmap_obstacles_device ALIAS mppi_costmap_obstacles_device)
target_include_directories(mppi_costmap_obstacles_device INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/libs/costmap2d/include)
target_link_libraries(mppi_costmap_obstacles_device INTERFACE mppi_ground_model)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_costmap_obstacles SOURCES tests/test_obstacles.cpp
                LIBRARIES mppi_cost_costmap_obstacles_objs LABELS cost unit)
  if(MPPI_WITH_CUDA)
    # CPU/GPU parity and incremental device upload; skips without a device.
    mppi_add_test(test_costmap_obstacles_cuda SOURCES tests/test_obstacles_cuda.cpp
                  LIBRARIES mppi_cost_costmap_obstacles_objs CUDA::cudart LABELS cost cuda gpu)
  endif()
endif()
