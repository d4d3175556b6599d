# `direct`, `smooth` and `spline` control parameterisations (CPU and CUDA).
mppi_add_plugin(mppi_parameterization_basic SOURCES parameterizations.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES parameterizations_cuda.cu LIBRARIES fmt::fmt)
if(MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates the maps, costs and shifts in the host's operations.
  target_compile_options(mppi_parameterization_basic_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_parameterizations SOURCES tests/test_parameterizations.cpp
                LIBRARIES mppi_parameterization_basic_objs mppi_sampler_gaussian_objs mppi_dynamics_toys_objs
                          mppi_cost_toys_objs
                LABELS parameterization)
endif()

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_parameterization_alloc SOURCES tests/test_parameterization_alloc.cpp
                LIBRARIES mppi_parameterization_basic_objs mppi_sampler_gaussian_objs mppi_dynamics_toys_objs
                          mppi_cost_toys_objs
                LABELS parameterization)
endif()
