# `simulator` transport: the built-in quadrotor world.
mppi_add_plugin(mppi_transport_simulator SOURCES sim_models.cpp simulator.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES mppi_quadrotor_model mppi_world)

if(MPPI_BUILD_TESTS)
  # The plant, sensors, estimator and transport, with the goal_sequence
  # provider as the mission's reference.
  mppi_add_test(test_simulator SOURCES tests/test_simulator.cpp
                LIBRARIES mppi_transport_simulator_objs mppi_reference_goal_sequence_objs fmt::fmt
                LABELS simulator unit)
  mppi_add_test(test_simulator_alloc SOURCES tests/test_simulator_alloc.cpp
                LIBRARIES mppi_transport_simulator_objs LABELS simulator unit)
endif()
