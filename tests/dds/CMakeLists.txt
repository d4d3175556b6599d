# DDS tests (the transport, mppi_dds, mppi_sim): loopback only, each test its own domain id.
if(NOT MPPI_WITH_DDS)
  return()
endif()
mppi_add_test(test_dds_transport SOURCES test_dds_transport.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_transport mppi_transport_dds)

# Interoperability: a Cyclone DDS program with types from Cyclone's own idlc,
# generated from the same IDL files.
find_package(CycloneDDS QUIET CONFIG)
if(CycloneDDS_FOUND)
  idlc_generate(TARGET mppi_cyclone_types FILES ${MPPI_IDL_FILES} BASE_DIR ${MPPI_IDL_DIR}
                INCLUDES ${MPPI_IDL_DIR} DEFAULT_EXTENSIBILITY final)
  add_executable(mppi_cyclone_peer cyclone_peer.cpp)
  target_link_libraries(mppi_cyclone_peer PRIVATE mppi_cyclone_types CycloneDDS::ddsc)
  target_compile_options(mppi_cyclone_peer PRIVATE -w)
  set_target_properties(mppi_cyclone_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  mppi_add_test(test_dds_cyclone SOURCES test_dds_cyclone.cpp LIBRARIES mppi_dds LABELS dds)
  add_dependencies(test_dds_cyclone mppi_transport_dds mppi_cyclone_peer)
  target_compile_definitions(test_dds_cyclone PRIVATE MPPI_CYCLONE_PEER="$<TARGET_FILE:mppi_cyclone_peer>")
else()
  message(STATUS "mppi: Cyclone DDS interop test skipped (cyclonedds-dev not found)")
endif()

mppi_add_test(test_dds_security SOURCES test_dds_security.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_security mppi_transport_dds)

# Network namespaces: two processes on a veth link (skips without CAP_NET_ADMIN).
add_executable(mppi_dds_probe netns_probe.cpp)
target_link_libraries(mppi_dds_probe PRIVATE mppi_dds)
set_target_properties(mppi_dds_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
mppi_add_test(test_dds_netns SOURCES test_dds_netns.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_netns mppi_dds_probe)
target_compile_definitions(test_dds_netns PRIVATE MPPI_DDS_PROBE="$<TARGET_FILE:mppi_dds_probe>")

# Two processes: mppi_run (dds transport, lock-step) and mppi_sim over loopback DDS.
if(TARGET mppi_sim AND TARGET mppi_run)
  # no_sanitizer: under ASan the two child processes (mppi_sim, mppi_run) report LeakSanitizer leaks at
  # exit from Fast DDS's process-wide state; the in-process DDS tests stay in the sanitizer stage.
  mppi_add_test(test_dds_two_process SOURCES test_dds_two_process.cpp
                LIBRARIES mppi_dds nlohmann_json::nlohmann_json LABELS dds no_sanitizer PROPERTIES TIMEOUT 600)
  add_dependencies(test_dds_two_process mppi_sim mppi_run mppi_transport_dds)
endif()

# The executive's failsafe over the dds transport (lock-step, this test plays the simulator).
mppi_add_test(test_dds_failsafe SOURCES test_dds_failsafe.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_failsafe mppi_transport_dds)

# Rollout markers, optimal path and a map cloud through the executive (lock-step, this test plays the simulator).
mppi_add_test(test_dds_viz SOURCES test_dds_viz.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_viz mppi_transport_dds)

# Goals through the executive: wire checks in the transport, the map check in the executive.
mppi_add_test(test_dds_goals SOURCES test_dds_goals.cpp LIBRARIES mppi_dds LABELS dds)
add_dependencies(test_dds_goals mppi_transport_dds)

# mppi_dds's pieces: both lock-step halves on a fake clock and over loopback, the command
# inversion, the participant shared per process and domain.
mppi_add_test(test_dds_lockstep SOURCES test_dds_lockstep.cpp LIBRARIES mppi_dds LABELS dds)

# mppi_sim's command line and outputs, this test as its controller. no_sanitizer: the child
# process (mppi_sim) is the one of test_dds_two_process.
if(TARGET mppi_sim)
  mppi_add_test(test_mppi_sim SOURCES test_mppi_sim.cpp LIBRARIES mppi_dds nlohmann_json::nlohmann_json
                LABELS dds no_sanitizer)
  add_dependencies(test_mppi_sim mppi_sim)
  if(TARGET mppi_run)
    add_dependencies(test_mppi_sim mppi_run)  # mppi_run --replay refuses mppi_sim's run.yaml
  endif()
endif()

# ROS 2 services (mppi/dds/service.hpp), parameter services and lifecycle over loopback,
# server and clients on participants of their own.
mppi_add_test(test_ros2_services SOURCES test_ros2_services.cpp LIBRARIES mppi_dds LABELS dds)

# mppi_run as a managed ROS 2 node (lifecycle, bond, parameters), this test as the other side.
# no_sanitizer: the child process is the one of test_dds_two_process.
if(TARGET mppi_run)
  mppi_add_test(test_ros2_node SOURCES test_ros2_node.cpp LIBRARIES mppi_dds nlohmann_json::nlohmann_json
                LABELS dds no_sanitizer)
  add_dependencies(test_ros2_node mppi_run mppi_transport_dds mppi_dynamics_ground mppi_sampler_gaussian
                   mppi_cost_ground_critics mppi_reference_goal_sequence mppi_reference_path mppi_smoother_savitzky_golay)
endif()

# Nav2's follow_path action server over loopback, this test as the action client.
mppi_add_test(test_ros2_follow_path SOURCES test_ros2_follow_path.cpp LIBRARIES mppi_dds LABELS dds)

# Nav2's controller interface: twist layouts, path checks, the costmap inbox, and the transport
# with this test as Nav2 (TF, speed limit, paths, cmd_vel). Compiles the plugin's nav2_io.cpp in.
mppi_add_test(test_dds_nav2 SOURCES test_dds_nav2.cpp ${PROJECT_SOURCE_DIR}/plugins/transport/dds/nav2_io.cpp
              LIBRARIES mppi_dds mppi_tf_buffer mppi_costmap_inbox LABELS dds)
target_include_directories(test_dds_nav2 PRIVATE ${PROJECT_SOURCE_DIR}/plugins/transport/dds)
add_dependencies(test_dds_nav2 mppi_transport_dds mppi_map_source_nav2_costmap)

# mppi_sim as Nav2's environment (--nav2) and mppi_run in controller_server's place, two processes.
# no_sanitizer: the children are the ones of test_dds_two_process.
if(TARGET mppi_sim AND TARGET mppi_run)
  mppi_add_test(test_nav2_two_process SOURCES test_nav2_two_process.cpp
                LIBRARIES mppi_dds nlohmann_json::nlohmann_json LABELS dds no_sanitizer PROPERTIES TIMEOUT 300)
  add_dependencies(test_nav2_two_process mppi_sim mppi_run mppi_transport_dds mppi_map_source_nav2_costmap)
endif()

# mppi_run as a drop-in for controller_server: mppi_sim --nav2 and mppi_run as a managed node, this
# test as lifecycle manager and behaviour tree (lifecycle, follow_path, parameters, rebuild).
# RUN_SERIAL: two lock-step processes with a 256-rollout controller.
if(TARGET mppi_sim AND TARGET mppi_run)
  mppi_add_test(test_nav2_drop_in SOURCES test_nav2_drop_in.cpp
                LIBRARIES mppi_dds nlohmann_json::nlohmann_json LABELS dds no_sanitizer
                PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)
  add_dependencies(test_nav2_drop_in mppi_sim mppi_run mppi_transport_dds mppi_map_source_nav2_costmap
                   mppi_cost_costmap_obstacles mppi_cost_ground_critics mppi_smoother_savitzky_golay mppi_reference_path
                   mppi_transport_ground_sim mppi_map_source_basic mppi_map_source_ground mppi_dynamics_ground
                   mppi_sampler_gaussian)
endif()

# A stale transform stops commanding: the executive with the dds transport's Nav2 interface in
# lock-step, the test as robot and Nav2, map -> odom withheld. RUN_SERIAL: its lock-step
# steps are timed against the wall clock, which a fully loaded 2-core machine stretches.
mppi_add_test(test_dds_nav2_failsafe SOURCES test_dds_nav2_failsafe.cpp LIBRARIES mppi_dds LABELS dds
              PROPERTIES RUN_SERIAL TRUE)
add_dependencies(test_dds_nav2_failsafe mppi_transport_dds)
