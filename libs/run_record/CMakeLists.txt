# mppi_run_record  a run as ROS 2 messages (CDR, ros2msg schemas from idl/ros2msg/)
#                  for the MCAP recording (run.record) and the live view:
#                  RunObservers of the executive (mppi/run_observer.hpp).
set(_msg_dir ${PROJECT_SOURCE_DIR}/idl/ros2msg)
file(GLOB_RECURSE _msgs CONFIGURE_DEPENDS ${_msg_dir}/*.msg)
set(_table ${CMAKE_CURRENT_BINARY_DIR}/ros2msg_texts.cpp)
add_custom_command(OUTPUT ${_table}
  COMMAND ${CMAKE_COMMAND} -DDIR=${_msg_dir} -DOUT=${_table} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_msgs.cmake
  DEPENDS ${_msgs} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_msgs.cmake
  COMMENT "ros2msg definitions (idl/ros2msg)")
add_library(mppi_run_record STATIC src/ros2msg.cpp src/run_messages.cpp src/mcap_recorder.cpp src/foxglove_live.cpp ${_table})
add_library(mppi::run_record ALIAS mppi_run_record)
target_include_directories(mppi_run_record PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mppi_run_record PUBLIC mppi_core mppi_mcap mppi_foxglove_ws PRIVATE fmt::fmt)
set_target_properties(mppi_run_record PROPERTIES POSITION_INDEPENDENT_CODE ON)
