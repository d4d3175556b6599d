# Every sampler plugin through the YAML pipeline and the optimizer: each one
# line of YAML, reaching the goal of a double integrator on the CPU, its bad
# values as one-line errors at their YAML position, and (with CUDA) the CPU
# and GPU optimizers' first update with each sampler (skipped without a device).
set(_libs)
if(MPPI_WITH_CUDA)
  set(_libs CUDA::cudart)
endif()
mppi_add_test(test_sampler_pipelines SOURCES test_sampler_pipelines.cpp LIBRARIES ${_libs} LABELS sampler pipeline)
if(MPPI_WITH_CUDA)
  target_compile_definitions(test_sampler_pipelines PRIVATE MPPI_TEST_WITH_CUDA=1)
endif()
add_dependencies(test_sampler_pipelines mppi_dynamics_toys mppi_sampler_gaussian mppi_sampler_colored
                 mppi_sampler_nln mppi_sampler_mixture mppi_smoother_savitzky_golay mppi_cost_toys)
