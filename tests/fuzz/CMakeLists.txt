# libFuzzer targets: only with MPPI_FUZZ=ON and clang.
if(NOT MPPI_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MPPI_FUZZ=ON needs clang (CMAKE_CXX_COMPILER=clang++); fuzz targets skipped")
  return()
endif()
# The reader is compiled into the fuzzer itself, so that it is instrumented.
add_executable(fuzz_manifest fuzz_manifest.cpp ${CMAKE_SOURCE_DIR}/core/src/manifest_reader.cpp)
target_include_directories(fuzz_manifest PRIVATE ${CMAKE_SOURCE_DIR}/core/include)
target_compile_definitions(fuzz_manifest PRIVATE EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES})
target_compile_options(fuzz_manifest PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
target_link_options(fuzz_manifest PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_manifest PRIVATE fmt::fmt)
set_target_properties(fuzz_manifest PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# A bounded run (a fixed number of inputs, not a time limit) on a copy of the seed corpus.
add_test(NAME fuzz.manifest_reader
  COMMAND ${CMAKE_COMMAND} -E env
          sh -c "rm -rf fuzz_corpus && cp -r '${CMAKE_CURRENT_SOURCE_DIR}/corpus/manifest' fuzz_corpus && '$<TARGET_FILE:fuzz_manifest>' -runs=200000 -seed=1 -max_len=8192 fuzz_corpus"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz.manifest_reader PROPERTIES LABELS fuzz TIMEOUT 600)
