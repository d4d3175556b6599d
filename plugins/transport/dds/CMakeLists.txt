# The `dds` transport plugin and the DDS node library shared with mppi_sim and the tests.
if(NOT MPPI_WITH_DDS)
  message(STATUS "mppi: dds transport skipped (Fast DDS not found)")
  return()
endif()
add_library(mppi_dds_node STATIC dds_node.cpp)
set_target_properties(mppi_dds_node PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mppi_dds_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mppi_dds_node PUBLIC mppi_ros2_msgs mppi_core)

mppi_add_plugin(mppi_transport_dds SOURCES dds_transport.cpp LIBRARIES mppi_dds_node)
