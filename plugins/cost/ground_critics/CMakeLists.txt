# Ground-robot critics with Nav2 MPPI's semantics: `constraint`, `goal`,
# `goal_angle`, `path_follow`, `path_align`, `path_angle`, `prefer_forward`,
# `twirling`, `velocity_deadband`.
mppi_add_plugin(mppi_cost_ground_critics SOURCES ground_critics.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES ground_critics_cuda.cu LIBRARIES fmt::fmt)
# No FMA contraction on the device: the CPU path's float operations.
target_compile_options(mppi_cost_ground_critics_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_ground_critics SOURCES tests/test_ground_critics.cpp
                LIBRARIES mppi_cost_ground_critics_objs LABELS cost unit)
  if(MPPI_WITH_CUDA)
    # CPU/GPU parity of every critic; skips without a device.
    mppi_add_test(test_ground_critics_cuda SOURCES tests/test_ground_critics_cuda.cpp
                  LIBRARIES mppi_cost_ground_critics_objs CUDA::cudart LABELS cost cuda gpu)
  endif()
endif()
