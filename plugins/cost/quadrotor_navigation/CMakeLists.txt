mppi_add_plugin(mppi_cost_quadrotor_navigation SOURCES quadrotor_navigation.cpp CUDA_SOURCES navigation_cuda.cu)
# Vectorise the lane loops in every build type (see the dynamics plugin).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_cost_quadrotor_navigation PRIVATE -ftree-vectorize -fvect-cost-model=dynamic -fno-trapping-math)
endif()
target_link_libraries(mppi_cost_quadrotor_navigation PRIVATE mppi_quadrotor_model)
