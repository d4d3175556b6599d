# mppi_foxglove_ws  a Foxglove WebSocket server (foxglove.websocket.v1) on
#                   Boost.Beast, one I/O thread, bounded per-client queues.
#                   Knows no message format: docs/observability.md.
find_package(Threads REQUIRED)
add_library(mppi_foxglove_ws STATIC src/server.cpp src/client_messages.cpp)
add_library(mppi::foxglove_ws ALIAS mppi_foxglove_ws)
target_include_directories(mppi_foxglove_ws PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mppi_foxglove_ws PRIVATE Boost::headers nlohmann_json::nlohmann_json PUBLIC Threads::Threads)
set_target_properties(mppi_foxglove_ws PROPERTIES POSITION_INDEPENDENT_CODE ON)
