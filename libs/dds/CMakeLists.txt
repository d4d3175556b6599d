# mppi_dds: ROS 2-compatible DDS participants and nodes (the process's shared
# participant per domain), the wire conversions and both halves of the
# lock-step protocol between controller and simulator. A shared library, so
# that every plugin and the app of one process see the same participants.
add_library(mppi_dds SHARED
  src/participant.cpp
  src/wire.cpp
  src/wait_clock.cpp
  src/lockstep_controller.cpp
  src/lockstep_simulator.cpp
  src/simulator_loop.cpp
  src/service.cpp
  src/ros2_parameters.cpp
  src/ros2_lifecycle.cpp
  src/ros2_follow_path.cpp
  src/twist.cpp)
add_library(mppi::dds ALIAS mppi_dds)
target_include_directories(mppi_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mppi_dds PUBLIC mppi_ros2_msgs mppi_core mppi_tf_buffer PRIVATE fmt::fmt)
set_target_properties(mppi_dds PROPERTIES OUTPUT_NAME mppi_dds)
install(TARGETS mppi_dds LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
