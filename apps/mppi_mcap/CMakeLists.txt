# mppi_mcap recover: repairs a recording cut short (the library target is mppi_mcap).
add_executable(mppi_mcap_tool main.cpp)
set_target_properties(mppi_mcap_tool PROPERTIES OUTPUT_NAME mppi_mcap)
target_link_libraries(mppi_mcap_tool PRIVATE mppi_mcap)
install(TARGETS mppi_mcap_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
