# `ground_sim` transport: a ground robot in a 2D world (docs/ground.md "The ground simulator").
mppi_add_plugin(mppi_transport_ground_sim SOURCES plant.cpp ground_sim.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt mppi_world mppi_ground_model mppi_ground_world)

if(MPPI_BUILD_TESTS)
  # The plant, the transport with a ground world (ground_world map source) and
  # the diff_drive dynamics for the state layout.
  mppi_add_test(test_ground_sim SOURCES tests/test_ground_sim.cpp
                LIBRARIES mppi_transport_ground_sim_objs mppi_map_source_ground_objs mppi_dynamics_ground_objs
                LABELS simulator unit)
endif()
