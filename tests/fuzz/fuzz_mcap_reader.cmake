# mppi::mcap::read_records, the reader of `mppi_mcap recover` (owner: observability).
if(COMMAND mppi_add_fuzzer AND TARGET mppi_mcap)
  mppi_add_fuzzer(fuzz_mcap_reader SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_mcap_reader.cpp
    INSTRUMENT ${CMAKE_SOURCE_DIR}/libs/mcap/src/reader.cpp ${CMAKE_SOURCE_DIR}/libs/mcap/src/writer.cpp
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/mcap_reader RUNS 100000 MAX_LEN 4096 TEST_NAME mcap_reader)
  target_link_libraries(fuzz_mcap_reader_replay PRIVATE mppi_mcap)
  if(TARGET fuzz_mcap_reader)
    target_include_directories(fuzz_mcap_reader PRIVATE ${CMAKE_SOURCE_DIR}/libs/mcap/include)
    if(MPPI_ZSTD_INCLUDE_DIR AND MPPI_ZSTD_LIBRARY)
      target_compile_definitions(fuzz_mcap_reader PRIVATE MPPI_MCAP_ZSTD=1)
      target_link_libraries(fuzz_mcap_reader PRIVATE ${MPPI_ZSTD_LIBRARY})
    endif()
  endif()
endif()
