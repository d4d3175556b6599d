# `double_integrator` and `unicycle` dynamics.
mppi_add_plugin(mppi_dynamics_toys SOURCES toy_dynamics.cpp EXPORT_SOURCES plugin.cpp CUDA_SOURCES toys_cuda.cu
                LIBRARIES fmt::fmt)
