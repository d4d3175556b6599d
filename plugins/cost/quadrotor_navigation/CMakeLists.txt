# `quadrotor_navigation` cost.
mppi_add_plugin(mppi_cost_quadrotor_navigation SOURCES quadrotor_navigation.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES navigation_cuda.cu LIBRARIES mppi_quadrotor_model)
# Vectorise the lane loops in every build type (see the dynamics plugin).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_cost_quadrotor_navigation_objs PRIVATE -ftree-vectorize -fvect-cost-model=dynamic
                         -fno-trapping-math)
endif()

# The fusable device side of this cost (navigation_device.cuh, with the
# formula header it includes), header-only: a dynamics whose fused rollout
# evaluates this cost inline links this target (the quadrotor does).
add_library(mppi_quadrotor_navigation_device INTERFACE)
add_library(mppi::quadrotor_navigation_device ALIAS mppi_quadrotor_navigation_device)
target_include_directories(mppi_quadrotor_navigation_device INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mppi_quadrotor_navigation_device INTERFACE mppi_quadrotor_model)
target_link_libraries(mppi_cost_quadrotor_navigation_objs PRIVATE mppi_quadrotor_navigation_device)

if(MPPI_BUILD_TESTS)
  # The cost's terms, evaluated with the quadrotor dynamics' state layout.
  mppi_add_test(test_quadrotor_cost SOURCES tests/test_quadrotor_cost.cpp
                LIBRARIES mppi_cost_quadrotor_navigation_objs mppi_dynamics_quadrotor_objs LABELS quadrotor unit)
endif()
