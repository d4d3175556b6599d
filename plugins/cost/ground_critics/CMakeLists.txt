# Ground-robot critics with Nav2 MPPI's semantics: `constraint`, `goal`,
# `goal_angle`, `path_follow`, `path_align`, `path_angle`, `prefer_forward`,
# `twirling`, `velocity_deadband`.
mppi_add_plugin(mppi_cost_ground_critics SOURCES ground_critics.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES ground_critics_cuda.cu LIBRARIES fmt::fmt)
# No FMA contraction on the device: the CPU path's float operations.
target_compile_options(mppi_cost_ground_critics_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
# The fusable device side of the critics (ground_critics_device.cuh, with the
# formula header it includes), header-only: a dynamics whose fused rollout
# evaluates the critics inline links this target (the ground dynamics does).
add_library(mppi_ground_critics_device INTERFACE)
add_library(mppi::ground_critics_device ALIAS mppi_ground_critics_device)
target_include_directories(mppi_ground_critics_device INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
# Vectorise the lane loops in every build type (as the quadrotor cost).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_cost_ground_critics_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-ftree-vectorize
                         -fvect-cost-model=dynamic -fno-trapping-math -fno-math-errno>)
endif()

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_ground_critics SOURCES tests/test_ground_critics.cpp
                LIBRARIES mppi_cost_ground_critics_objs LABELS cost unit)
  # The critics in the core's CPU optimizer, following a path (the Gaussian sampler's classes).
  mppi_add_test(test_ground_critics_loop SOURCES tests/test_ground_critics_loop.cpp
                LIBRARIES mppi_cost_ground_critics_objs mppi_sampler_gaussian_objs LABELS cost integration)
  # The reference's speed limit with the diff_drive dynamics and the constraint critic.
  mppi_add_test(test_ground_speed_limit SOURCES tests/test_ground_speed_limit.cpp
                LIBRARIES mppi_cost_ground_critics_objs mppi_dynamics_ground_objs mppi_sampler_gaussian_objs
                LABELS cost integration)
  if(MPPI_WITH_CUDA)
    # The same with the CPU/GPU parity case under the limit; skips it without a device.
    mppi_add_test(test_ground_speed_limit_cuda SOURCES tests/test_ground_speed_limit.cpp
                  LIBRARIES mppi_cost_ground_critics_objs mppi_dynamics_ground_objs mppi_sampler_gaussian_objs
                  CUDA::cudart LABELS cost cuda gpu)
    target_compile_definitions(test_ground_speed_limit_cuda PRIVATE MPPI_TEST_WITH_CUDA)
    # CPU/GPU parity of every critic, alone and through the core's optimizers; skips without a device.
    mppi_add_test(test_ground_critics_cuda SOURCES tests/test_ground_critics_cuda.cpp
                  LIBRARIES mppi_cost_ground_critics_objs mppi_dynamics_toys_objs mppi_sampler_gaussian_objs CUDA::cudart
                  LABELS cost cuda gpu)
  endif()
endif()
