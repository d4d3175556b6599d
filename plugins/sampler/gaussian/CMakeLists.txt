# `gaussian` sampler.
mppi_add_plugin(mppi_sampler_gaussian SOURCES gaussian_sampler.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES gaussian_cuda.cu LIBRARIES fmt::fmt)
if(MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates the Philox/Box-Muller arithmetic
  # in the same order as the host (normals bit-identical, not just close).
  target_compile_options(mppi_sampler_gaussian_objs PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()
