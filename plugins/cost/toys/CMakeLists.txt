# `quadratic_goal` cost.
mppi_add_plugin(mppi_cost_toys SOURCES quadratic_goal.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES quadratic_goal_cuda.cu LIBRARIES fmt::fmt)
