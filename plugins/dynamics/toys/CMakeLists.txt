mppi_add_plugin(mppi_dynamics_toys SOURCES toy_dynamics.cpp CUDA_SOURCES toys_cuda.cu)
