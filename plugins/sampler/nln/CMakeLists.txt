# `nln` sampler: normal-log-normal noise (the log-MPPI sampler).
mppi_add_plugin(mppi_sampler_nln SOURCES nln_sampler.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES nln_cuda.cu LIBRARIES fmt::fmt)
if(MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates Philox, Box-Muller and exp in the host's order.
  target_compile_options(mppi_sampler_nln_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()

# Vectorise the lane loops (their selects need -fno-trapping-math; no reassociation, same results).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_sampler_nln_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>)
endif()

if(MPPI_BUILD_TESTS)
  set(_libs mppi_sampler_nln_objs mppi_sampler_gaussian_objs)
  if(MPPI_WITH_CUDA)
    list(APPEND _libs CUDA::cudart)
  endif()
  # Moments of both factors, the published parameters, determinism, bad
  # parameters and (with CUDA) CPU/GPU parity, skipped visibly without a device.
  mppi_add_test(test_nln_sampler SOURCES tests/test_nln_sampler.cpp LIBRARIES ${_libs} LABELS sampler unit)
endif()
