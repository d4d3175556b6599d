# parse_client_message, the Foxglove WebSocket server's client message reader (owner: observability).
if(COMMAND mppi_add_fuzzer AND TARGET mppi_foxglove_ws)
  mppi_add_fuzzer(fuzz_foxglove SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_foxglove.cpp
    INSTRUMENT ${CMAKE_SOURCE_DIR}/libs/foxglove_ws/src/client_messages.cpp
    LIBRARIES nlohmann_json::nlohmann_json
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/foxglove RUNS 200000 MAX_LEN 4096 TEST_NAME foxglove_client_messages)
  target_include_directories(fuzz_foxglove_replay PRIVATE ${CMAKE_SOURCE_DIR}/libs/foxglove_ws/include)
  target_link_libraries(fuzz_foxglove_replay PRIVATE mppi_foxglove_ws)
  if(TARGET fuzz_foxglove)
    target_include_directories(fuzz_foxglove PRIVATE ${CMAKE_SOURCE_DIR}/libs/foxglove_ws/include)
  endif()
endif()
