# The CUDA side of the plugin ABI, proved by a spike.
# Two plugin libraries (a dynamics and a cost), each with its own kernels,
# captured by core-side code into one CUDA graph and replayed many times.
if(NOT MPPI_WITH_CUDA)
  return()
endif()
set(_spike_dir ${CMAKE_BINARY_DIR}/tests/cuda_spike_plugins)
mppi_add_plugin(mppi_spike_dynamics SOURCES spike_dynamics.cpp CUDA_SOURCES spike_dynamics_cuda.cu
                OUTPUT_DIRECTORY ${_spike_dir} NO_INSTALL)
mppi_add_plugin(mppi_spike_cost SOURCES spike_cost.cpp CUDA_SOURCES spike_cost_cuda.cu
                OUTPUT_DIRECTORY ${_spike_dir} NO_INSTALL)
mppi_add_test(test_cuda_spike SOURCES test_cuda_spike.cu LIBRARIES CUDA::cudart ${CMAKE_DL_LIBS}
              LABELS cuda gpu)
set_target_properties(test_cuda_spike PROPERTIES CUDA_RUNTIME_LIBRARY Shared)
target_compile_definitions(test_cuda_spike PRIVATE MPPI_SPIKE_PLUGIN_DIR="${_spike_dir}")
add_dependencies(test_cuda_spike mppi_spike_dynamics mppi_spike_cost)
