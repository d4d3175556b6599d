# `quadrotor` dynamics.
mppi_add_plugin(mppi_dynamics_quadrotor SOURCES quadrotor_dynamics.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES quadrotor_cuda.cu LIBRARIES mppi_quadrotor_model)
# The lane loops must vectorise in every build type (RelWithDebInfo is -O2,
# whose very-cheap cost model rejects loops that need a scalar epilogue).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_dynamics_quadrotor_objs PRIVATE -ftree-vectorize -fvect-cost-model=dynamic
                         -fno-trapping-math)
endif()
# The fused CUDA rollout with quadrotor_navigation compiles that cost's device
# header (navigation_device.cuh) in: mppi::quadrotor_navigation_device,
# defined by plugins/cost/quadrotor_navigation.
target_link_libraries(mppi_dynamics_quadrotor_objs PRIVATE mppi::quadrotor_navigation_device)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_quadrotor_dynamics SOURCES tests/test_quadrotor_dynamics.cpp
                LIBRARIES mppi_dynamics_quadrotor_objs LABELS quadrotor unit)
endif()
