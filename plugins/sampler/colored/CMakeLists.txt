# `colored` sampler: power-law (1/f^beta) noise along the horizon.
mppi_add_plugin(mppi_sampler_colored SOURCES colored_sampler.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES colored_cuda.cu LIBRARIES fmt::fmt)
if(MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates the Philox/Box-Muller arithmetic
  # and the filter sums in the host's order (bit-identical numbers).
  target_compile_options(mppi_sampler_colored_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()

# Vectorise the lane loops (their selects need -fno-trapping-math; no reassociation, same results).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mppi_sampler_colored_objs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>)
endif()

if(MPPI_BUILD_TESTS)
  set(_libs mppi_sampler_colored_objs mppi_sampler_gaussian_objs)
  if(MPPI_WITH_CUDA)
    list(APPEND _libs CUDA::cudart)
  endif()
  # Statistics, determinism, the white case against `gaussian`, bad parameters,
  # and (with CUDA) CPU/GPU parity, skipped visibly without a device.
  mppi_add_test(test_colored_sampler SOURCES tests/test_colored_sampler.cpp LIBRARIES ${_libs}
                LABELS sampler unit)
endif()
if(MPPI_BUILD_TESTS)
  add_dependencies(test_colored_sampler mppi_sampler_colored)  # the registry test loads it
endif()
