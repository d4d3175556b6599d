add_executable(mppi_run main.cpp trials.cpp)
target_link_libraries(mppi_run PRIVATE mppi_core fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(mppi_run PRIVATE
  MPPI_SOURCE_SCRIPTS_DIR="${CMAKE_SOURCE_DIR}/scripts"
  MPPI_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/mppi/scripts")
install(TARGETS mppi_run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
