# `ground_sim` transport: a ground robot in a 2D world (docs/ground.md "The ground simulator").
mppi_add_plugin(mppi_transport_ground_sim SOURCES plant.cpp ground_sim.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt mppi_world mppi_ground_model mppi_ground_world)

if(MPPI_BUILD_TESTS)
  # The plant, the transport with a ground world (ground_world map source) and
  # the diff_drive dynamics for the state layout.
  mppi_add_test(test_ground_sim SOURCES tests/test_ground_sim.cpp
                LIBRARIES mppi_transport_ground_sim_objs mppi_map_source_ground_objs mppi_dynamics_ground_objs
                LABELS simulator unit)
  mppi_add_test(test_ground_sim_alloc SOURCES tests/test_ground_sim_alloc.cpp
                LIBRARIES mppi_transport_ground_sim_objs mppi_map_source_ground_objs mppi_dynamics_ground_objs
                LABELS simulator unit)
  # scripts/plot_run.py on the ground run folder written by test_ground_sim
  # (Debian's python3-matplotlib; skipped when /usr/bin/python3 lacks it).
  execute_process(COMMAND /usr/bin/python3 -c "import matplotlib, numpy" RESULT_VARIABLE _mpl_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(_mpl_rc EQUAL 0)
    set(_fx ${CMAKE_BINARY_DIR}/tests/ground_plot_fixture)
    add_test(NAME plot_run_ground_figures
      COMMAND sh -c "\"$<TARGET_FILE:test_ground_sim>\" --gtest_filter=GroundSimOutput.WritesPlotFixture >/dev/null && /usr/bin/python3 \"${CMAKE_SOURCE_DIR}/scripts/plot_run.py\" --strict \"${_fx}\" && for f in top_view states; do test -s \"${_fx}/$f.png\" || exit 1; done")
    set_tests_properties(plot_run_ground_figures PROPERTIES LABELS "simulator;plots")
  endif()
endif()

if(MPPI_BUILD_TESTS)
  # Command-delay compensation in closed loop (a slalom path, three short runs through the plugins
  # this build made).
  mppi_add_test(test_ground_sim_delay_loop SOURCES tests/test_ground_sim_delay_loop.cpp
                LABELS simulator integration)
  add_dependencies(test_ground_sim_delay_loop mppi_transport_ground_sim mppi_map_source_ground mppi_map_source_basic
                   mppi_dynamics_ground mppi_cost_ground_critics mppi_reference_path mppi_sampler_gaussian
                   mppi_smoother_savitzky_golay)
endif()
