# The simulator plugin through the registry, and closed-loop flights; its own
# tests (test_simulator, test_simulator_alloc) are in plugins/transport/simulator/tests.
if(TARGET mppi_transport_simulator AND TARGET mppi_dynamics_quadrotor AND TARGET mppi_map_source_forest)
  mppi_add_test(test_simulator_plugin SOURCES test_simulator_plugin.cpp LABELS simulator integration)
  add_dependencies(test_simulator_plugin mppi_transport_simulator mppi_dynamics_quadrotor mppi_map_source_forest)
endif()
# MPPI flies config/forest_3d_poc.yaml to G1 at reduced K in the built-in simulator.
if(TARGET mppi_transport_simulator AND TARGET mppi_dynamics_quadrotor AND TARGET mppi_map_source_forest
   AND TARGET mppi_cost_quadrotor_navigation AND TARGET mppi_map_source_basic AND TARGET mppi_sampler_gaussian
   AND TARGET mppi_smoother_savitzky_golay)
  mppi_add_test(test_closed_loop_flight SOURCES test_closed_loop_flight.cpp LABELS simulator integration flight)
  add_dependencies(test_closed_loop_flight mppi_transport_simulator mppi_dynamics_quadrotor mppi_map_source_forest
                   mppi_cost_quadrotor_navigation mppi_map_source_basic mppi_sampler_gaussian mppi_smoother_savitzky_golay)
endif()

# scripts/plot_run.py on a complete run folder written by test_simulator
# (Debian's python3-matplotlib; skipped when /usr/bin/python3 lacks it).
if(TARGET test_simulator)
  execute_process(COMMAND /usr/bin/python3 -c "import matplotlib, numpy" RESULT_VARIABLE _mpl_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(_mpl_rc EQUAL 0)
    set(_fx ${CMAKE_BINARY_DIR}/tests/plot_fixture)
    add_test(NAME plot_run_figures
      COMMAND sh -c "\"$<TARGET_FILE:test_simulator>\" --gtest_filter=SimulatorOutput.WritesPlotFixture >/dev/null && /usr/bin/python3 \"${CMAKE_SOURCE_DIR}/scripts/plot_run.py\" --strict \"${_fx}\" && for f in trajectory_3d top_view map_layer states; do test -s \"${_fx}/$f.png\" || exit 1; done")
    set_tests_properties(plot_run_figures PROPERTIES LABELS "simulator;plots")
  else()
    message(STATUS "mppi: plot_run_figures test skipped (/usr/bin/python3 has no matplotlib/numpy)")
  endif()
endif()
