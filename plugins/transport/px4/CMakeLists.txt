# The `px4` transport: the controller on a PX4 vehicle in Offboard mode over
# PX4's uXRCE-DDS topics (px4_msgs), no ROS 2 needed (docs/px4.md). Over
# mppi_dds (participants, the lock-step protocol with mppi_sim --px4) and
# mppi_px4 (frames, setpoints, the Offboard logic).
if(NOT MPPI_WITH_DDS)
  message(STATUS "mppi: px4 transport skipped (Fast DDS not found)")
  return()
endif()
mppi_add_plugin(mppi_transport_px4 SOURCES px4_transport.cpp LIBRARIES mppi_px4_dds)
