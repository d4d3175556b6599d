# The MCAP recording (libs/mcap, libs/run_record) and the live Foxglove view,
# checked with the official readers of tests/node (skipped without node).
mppi_add_test(test_run_observer SOURCES test_run_observer.cpp LABELS observability threads)
add_dependencies(test_run_observer mppi_dynamics_toys mppi_sampler_gaussian mppi_cost_toys mppi_transport_model_sim
                 mppi_reference_goal_sequence)
if(TARGET mppi_run)
  mppi_add_test(test_mcap SOURCES test_mcap.cpp LIBRARIES mppi_run_record nlohmann_json::nlohmann_json
                LABELS observability)
  target_compile_definitions(test_mcap PRIVATE MPPI_RUN_EXE="$<TARGET_FILE:mppi_run>"
                             MPPI_MCAP_EXE="$<TARGET_FILE:mppi_mcap_tool>")
  add_dependencies(test_mcap mppi_run mppi_mcap_tool mppi_dynamics_toys mppi_sampler_gaussian mppi_cost_toys
                   mppi_transport_model_sim mppi_reference_goal_sequence)
  mppi_add_test(test_foxglove SOURCES test_foxglove.cpp LIBRARIES mppi_foxglove_ws nlohmann_json::nlohmann_json
                Boost::headers LABELS observability)
  target_compile_definitions(test_foxglove PRIVATE MPPI_RUN_EXE="$<TARGET_FILE:mppi_run>")
  add_dependencies(test_foxglove mppi_run mppi_dynamics_toys mppi_sampler_gaussian mppi_cost_toys
                   mppi_transport_model_sim mppi_reference_goal_sequence)
endif()
