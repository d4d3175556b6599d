# mppi_sim: the built-in simulator as its own process on a ROS 2 (DDS) network.
if(NOT MPPI_WITH_DDS OR NOT TARGET mppi_dds_node)
  message(STATUS "mppi: mppi_sim skipped (needs the dds transport)")
  return()
endif()
add_executable(mppi_sim main.cpp)
target_link_libraries(mppi_sim PRIVATE mppi_core mppi_dds_node mppi_quadrotor_model mppi_world fmt::fmt CLI11::CLI11)
target_compile_definitions(mppi_sim PRIVATE
  MPPI_SOURCE_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/scripts"
  MPPI_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mppi/scripts")
install(TARGETS mppi_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
