mppi_add_plugin(mppi_transport_model_sim SOURCES model_sim.cpp LIBRARIES fmt::fmt mppi_world)
