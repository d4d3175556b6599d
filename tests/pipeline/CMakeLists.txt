mppi_add_test(test_pipeline SOURCES test_pipeline.cpp LABELS pipeline)
# loads the toy plugins from the build tree through the registry
add_dependencies(test_pipeline mppi_dynamics_toys mppi_sampler_gaussian mppi_smoother_savitzky_golay
                 mppi_cost_toys)

mppi_add_test(test_pipeline_parameterization SOURCES test_pipeline_parameterization.cpp LABELS pipeline)
add_dependencies(test_pipeline_parameterization mppi_dynamics_toys mppi_sampler_gaussian mppi_cost_toys
                 mppi_parameterization_basic)
