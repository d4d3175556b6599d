add_executable(mppi_bench main.cpp)
target_link_libraries(mppi_bench PRIVATE mppi_core fmt::fmt CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(mppi_bench PRIVATE MPPI_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
install(TARGETS mppi_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
