# mppi_run as a program: exit codes and summary status, the crash reporter,
# --trials and signals, the output folder policy, command line validation,
# run.yaml and --replay. The tests run build/bin/mppi_run as a child process.
if(TARGET mppi_run)
  set(_apps_plugins ${CMAKE_CURRENT_BINARY_DIR}/plugins)
  mppi_add_plugin(test_crash_cost SOURCES crash_cost.cpp OUTPUT_DIRECTORY ${_apps_plugins} NO_INSTALL)
  if(MPPI_SANITIZE)
    # The null dereference under test must fault (SIGSEGV), not stop in UBSan's null check.
    set_source_files_properties(crash_cost.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=null")
  endif()
  mppi_add_test(test_mppi_run SOURCES test_mppi_run.cpp LIBRARIES nlohmann_json::nlohmann_json LABELS apps)
  target_compile_definitions(test_mppi_run PRIVATE MPPI_RUN_EXE="$<TARGET_FILE:mppi_run>"
                             MPPI_APPS_TEST_PLUGINS="${_apps_plugins}")
  add_dependencies(test_mppi_run mppi_run test_crash_cost mppi_dynamics_toys mppi_sampler_gaussian
                   mppi_smoother_savitzky_golay mppi_cost_toys mppi_transport_model_sim mppi_reference_goal_sequence)
endif()

# mppi_bench's sampler and parameterisation presets, run as a child process.
if(TARGET mppi_bench)
  mppi_add_test(test_mppi_bench SOURCES test_mppi_bench.cpp LIBRARIES nlohmann_json::nlohmann_json LABELS apps)
  target_compile_definitions(test_mppi_bench PRIVATE MPPI_BENCH_EXE="$<TARGET_FILE:mppi_bench>")
  add_dependencies(test_mppi_bench mppi_bench mppi_dynamics_toys mppi_sampler_gaussian mppi_sampler_colored
                   mppi_sampler_nln mppi_sampler_mixture mppi_smoother_savitzky_golay mppi_cost_toys
                   mppi_reference_goal_sequence mppi_parameterization_basic)
endif()
