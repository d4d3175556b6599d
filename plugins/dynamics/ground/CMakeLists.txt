# `diff_drive`, `omni`, `ackermann` and `diff_drive_wheels` dynamics (docs/ground.md).
mppi_add_plugin(mppi_dynamics_ground SOURCES ground_dynamics.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES ground_cuda.cu LIBRARIES mppi_ground_model fmt::fmt)
# The fused rollout with costs compiles the device sides of the ground
# critics and of the obstacles cost in (header-only).
target_link_libraries(mppi_dynamics_ground_objs PRIVATE mppi::ground_critics_device
                      mppi::costmap_obstacles_device)
# CPU and GPU evaluate mppi/ground/models.hpp with the same rounding: no
# contraction into FMA on either side (ISO C++ already means
# -ffp-contract=off for GCC; nvcc contracts unless told not to).
target_compile_options(mppi_dynamics_ground_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>
                       $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
# The lane loops (selects between computed values) vectorise only when GCC may
# evaluate both sides of a select: -fno-trapping-math (no FP traps; the
# values are the same). RelWithDebInfo's -O2 very-cheap cost model rejects
# loops that need a scalar epilogue: the dynamic model in every build type.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_dynamics_ground_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>
                         $<$<COMPILE_LANGUAGE:CXX>:-ftree-vectorize> $<$<COMPILE_LANGUAGE:CXX>:-fvect-cost-model=dynamic>)
endif()

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_ground_dynamics SOURCES tests/test_ground_dynamics.cpp
                LIBRARIES mppi_dynamics_ground_objs LABELS ground unit)
  if(MPPI_WITH_CUDA)
    mppi_add_test(test_ground_cuda SOURCES tests/test_ground_cuda.cpp
                  LIBRARIES mppi_dynamics_ground_objs mppi::costmap_obstacles_device CUDA::cudart
                  LABELS ground cuda gpu)
  endif()
endif()
