mppi_add_plugin(mppi_sampler_gaussian SOURCES gaussian_sampler.cpp CUDA_SOURCES gaussian_cuda.cu)
if(TARGET mppi_sampler_gaussian AND MPPI_WITH_CUDA)
  # No FMA contraction: the device evaluates the Philox/Box-Muller arithmetic
  # in the same order as the host (normals bit-identical, not just close).
  target_compile_options(mppi_sampler_gaussian PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()
