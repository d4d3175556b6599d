# The px4 transport and mppi_sim --px4 (docs/px4.md): loopback only, each test its own domain id.
if(NOT MPPI_WITH_DDS OR NOT TARGET mppi_px4_dds)
  return()
endif()
# In one process: configuration errors, malformed PX4 messages (this test plays PX4's topics).
mppi_add_test(test_px4_transport SOURCES test_px4_transport.cpp LIBRARIES mppi_px4_dds LABELS dds px4)
add_dependencies(test_px4_transport mppi_transport_px4 mppi_dynamics_quadrotor mppi_dynamics_toys)

# Two processes: mppi_run (px4 transport, lock-step) and mppi_sim --px4 fly a short mission.
# no_sanitizer: as test_dds_two_process (Fast DDS's process-wide state in the children at exit).
if(TARGET mppi_sim AND TARGET mppi_run)
  mppi_add_test(test_px4_two_process SOURCES test_px4_two_process.cpp
                LIBRARIES mppi_dds nlohmann_json::nlohmann_json LABELS dds px4 no_sanitizer PROPERTIES TIMEOUT 300)
  add_dependencies(test_px4_two_process mppi_sim mppi_run mppi_transport_px4 mppi_transport_fault_injection)
endif()
