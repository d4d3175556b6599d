add_executable(mppi_plugins main.cpp)
target_link_libraries(mppi_plugins PRIVATE mppi_core fmt::fmt CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS mppi_plugins RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
