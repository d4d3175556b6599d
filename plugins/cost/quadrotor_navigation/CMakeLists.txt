mppi_add_plugin(mppi_cost_quadrotor_navigation SOURCES quadrotor_navigation.cpp CUDA_SOURCES navigation_cuda.cu)
# Vectorise the lane loops in every build type (see the dynamics plugin).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_cost_quadrotor_navigation PRIVATE -ftree-vectorize -fvect-cost-model=dynamic -fno-trapping-math)
endif()
target_link_libraries(mppi_cost_quadrotor_navigation PRIVATE mppi_quadrotor_model)

# The fusable device side of this cost (navigation_device.cuh, with the
# formula header it includes), header-only: a dynamics whose fused rollout
# evaluates this cost inline links this target (the quadrotor does).
add_library(mppi_quadrotor_navigation_device INTERFACE)
add_library(mppi::quadrotor_navigation_device ALIAS mppi_quadrotor_navigation_device)
target_include_directories(mppi_quadrotor_navigation_device INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mppi_quadrotor_navigation_device INTERFACE mppi_quadrotor_model)
target_link_libraries(mppi_cost_quadrotor_navigation PRIVATE mppi_quadrotor_navigation_device)
