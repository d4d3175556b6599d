# The quadrotor model, dynamics and navigation cost. The plugin sources are
# compiled into the test so that the classes can be constructed directly.
set(_quad_plugins ${CMAKE_SOURCE_DIR}/plugins/dynamics/quadrotor/quadrotor_dynamics.cpp
                  ${CMAKE_SOURCE_DIR}/plugins/cost/quadrotor_navigation/quadrotor_navigation.cpp)
mppi_add_test(test_quadrotor
  SOURCES test_quadrotor_model.cpp test_quadrotor_dynamics.cpp test_quadrotor_cost.cpp ${_quad_plugins}
  LIBRARIES mppi_quadrotor_model LABELS quadrotor unit)
target_include_directories(test_quadrotor PRIVATE ${CMAKE_SOURCE_DIR}/plugins/dynamics/quadrotor
                           ${CMAKE_SOURCE_DIR}/plugins/cost/quadrotor_navigation)

# The same plugins loaded from the built libraries through the registry.
if(TARGET mppi_dynamics_quadrotor AND TARGET mppi_cost_quadrotor_navigation)
  mppi_add_test(test_quadrotor_registry SOURCES test_quadrotor_registry.cpp LABELS quadrotor integration)
  add_dependencies(test_quadrotor_registry mppi_dynamics_quadrotor mppi_cost_quadrotor_navigation)
endif()
