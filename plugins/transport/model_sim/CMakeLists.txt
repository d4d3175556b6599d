# `model_sim` transport: the pipeline's own dynamics as the plant.
mppi_add_plugin(mppi_transport_model_sim SOURCES model_sim.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt mppi_world)
