# The `dds` transport plugin, over mppi_dds (libs/dds: participants, wire
# conversions, the controller's half of the lock-step protocol).
if(NOT MPPI_WITH_DDS)
  message(STATUS "mppi: dds transport skipped (Fast DDS not found)")
  return()
endif()
mppi_add_plugin(mppi_transport_dds SOURCES dds_transport.cpp ros2_node.cpp nav2_io.cpp LIBRARIES mppi_dds mppi_tf_buffer)
