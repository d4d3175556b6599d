# The quadrotor model math shared by the plugins and the simulator
# (libs/quadrotor_model). The dynamics' and the cost's own tests are in their
# folders (plugins/dynamics/quadrotor/tests, plugins/cost/quadrotor_navigation/tests).
mppi_add_test(test_quadrotor_model SOURCES test_quadrotor_model.cpp LIBRARIES mppi_quadrotor_model
              LABELS quadrotor unit)

# Both plugins loaded from the built libraries through the registry.
if(TARGET mppi_dynamics_quadrotor AND TARGET mppi_cost_quadrotor_navigation)
  mppi_add_test(test_quadrotor_registry SOURCES test_quadrotor_registry.cpp LABELS quadrotor integration)
  add_dependencies(test_quadrotor_registry mppi_dynamics_quadrotor mppi_cost_quadrotor_navigation)
endif()
