# The run manifest reader (apps/common/manifest.cpp: run.yaml, mppi_run --replay)
# and the pipeline loader on the configuration it records.
if(COMMAND mppi_add_fuzzer AND TARGET mppi_app_common)
  find_package(OpenSSL REQUIRED)
  mppi_add_fuzzer(fuzz_run_manifest SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_run_manifest.cpp
    ${CMAKE_SOURCE_DIR}/apps/common/manifest.cpp
    LIBRARIES yaml-cpp fmt::fmt OpenSSL::Crypto
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/run_manifest RUNS 50000 MAX_LEN 4096 TEST_NAME run_manifest)
  foreach(_t fuzz_run_manifest fuzz_run_manifest_replay)
    if(TARGET ${_t})
      target_include_directories(${_t} PRIVATE ${CMAKE_SOURCE_DIR}/apps/common)
    endif()
  endforeach()
endif()
