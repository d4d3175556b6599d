# mppi_sim: the built-in simulator as its own process on a ROS 2 (DDS) network.
if(NOT MPPI_WITH_DDS OR NOT TARGET mppi_dds)
  message(STATUS "mppi: mppi_sim skipped (needs Fast DDS)")
  return()
endif()
add_executable(mppi_sim main.cpp nav2_env.cpp)
target_link_libraries(mppi_sim PRIVATE mppi_core mppi_dds mppi_px4_dds mppi_costmap2d mppi_tf_buffer mppi_app_common fmt::fmt
                      CLI11::CLI11)
install(TARGETS mppi_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
