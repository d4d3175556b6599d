# `mixture` sampler: shares of the rollouts drawn from other distributions.
mppi_add_plugin(mppi_sampler_mixture SOURCES mixture_sampler.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES mixture_cuda.cu LIBRARIES fmt::fmt)
if(MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates Philox, Box-Muller and the offsets in the host's order.
  target_compile_options(mppi_sampler_mixture_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()

# Vectorise the lane loops (their selects need -fno-trapping-math; no reassociation, same results).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_sampler_mixture_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>)
endif()

if(MPPI_BUILD_TESTS)
  set(_libs mppi_sampler_mixture_objs mppi_sampler_gaussian_objs)
  if(MPPI_WITH_CUDA)
    list(APPEND _libs CUDA::cudart)
  endif()
  # The shares, each component's mean and variance, the base component against
  # `gaussian`, determinism, bad parameters and (with CUDA) CPU/GPU parity of
  # both device paths, skipped visibly without a device.
  mppi_add_test(test_mixture_sampler SOURCES tests/test_mixture_sampler.cpp LIBRARIES ${_libs}
                LABELS sampler unit)
endif()
