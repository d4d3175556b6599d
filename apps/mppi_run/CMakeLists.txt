add_executable(mppi_run main.cpp trials.cpp)
target_link_libraries(mppi_run PRIVATE mppi_core mppi_app_common mppi_run_record fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(mppi_run PRIVATE MPPI_BUILD_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
install(TARGETS mppi_run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
