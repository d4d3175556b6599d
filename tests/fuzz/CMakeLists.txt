# Fuzz targets (libFuzzer) and their corpus replays.
#
# mppi_add_fuzzer(<name> SOURCES <files...> [INSTRUMENT <core sources...>]
#                 [LIBRARIES <libs...>] [CORPUS <dir>] [RUNS <n>] [MAX_LEN <n>]
#                 [TEST_NAME <suffix>])
#   <files> define `extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t)`.
#   - always (any compiler): <name>_replay, the same files with replay_main.cpp
#     linked against mppi_core and LIBRARIES, and the ctest `<name>_corpus` that feeds every
#     file of CORPUS through the target once (a regression test: commit each
#     input the fuzzer found, once fixed, into the corpus).
#   - MPPI_FUZZ=ON with clang: the libFuzzer binary build/tests/fuzz/<name>
#     (-fsanitize=fuzzer,address,undefined). INSTRUMENT lists core sources to
#     compile into it (then instrumented, and mppi_core is not linked; give the
#     libraries they need in LIBRARIES); without INSTRUMENT it links mppi_core.
#     With CORPUS, the ctest `fuzz.<TEST_NAME or name>` runs a bounded session
#     (RUNS inputs, default 200000, fixed seed) on a copy of the corpus.
#   Run by hand, e.g.:
#     build-fuzz/tests/fuzz/fuzz_config -max_total_time=600 tests/fuzz/corpus/config
function(mppi_add_fuzzer name)
  cmake_parse_arguments(F "" "CORPUS;RUNS;MAX_LEN;TEST_NAME" "SOURCES;INSTRUMENT;LIBRARIES" ${ARGN})
  if(NOT F_RUNS)
    set(F_RUNS 200000)
  endif()
  if(NOT F_MAX_LEN)
    set(F_MAX_LEN 4096)
  endif()
  if(NOT F_TEST_NAME)
    set(F_TEST_NAME ${name})
  endif()
  set(_out ${CMAKE_BINARY_DIR}/tests/fuzz)

  add_executable(${name}_replay ${F_SOURCES} ${CMAKE_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE mppi_core ${F_LIBRARIES})
  target_include_directories(${name}_replay PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/tests)
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_out})
  if(F_CORPUS)
    add_test(NAME ${name}_corpus COMMAND ${name}_replay ${F_CORPUS})
    set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz;unit")
  endif()

  if(MPPI_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(${name} ${F_SOURCES} ${F_INSTRUMENT})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer -g -O1)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core/include ${CMAKE_SOURCE_DIR}/core/src
                               ${CMAKE_SOURCE_DIR}/tests)
    if(F_INSTRUMENT)
      target_link_libraries(${name} PRIVATE fmt::fmt ${F_LIBRARIES})
    else()
      target_link_libraries(${name} PRIVATE mppi_core ${F_LIBRARIES})
    endif()
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_out})
    if(F_CORPUS)
      set(_work ${CMAKE_CURRENT_BINARY_DIR}/${name}_corpus)
      add_test(NAME fuzz.${F_TEST_NAME}
        COMMAND sh -c "rm -rf '${_work}' && cp -r '${F_CORPUS}' '${_work}' && '$<TARGET_FILE:${name}>' -runs=${F_RUNS} -seed=1 -max_len=${F_MAX_LEN} -rss_limit_mb=2048 '${_work}'"
        WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
      set_tests_properties(fuzz.${F_TEST_NAME} PROPERTIES LABELS "fuzz;no_sanitizer" TIMEOUT 600)
    endif()
  endif()
endfunction()

if(MPPI_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MPPI_FUZZ=ON needs clang (CMAKE_CXX_COMPILER=clang++): only the corpus replays are built")
endif()

set(_core ${CMAKE_SOURCE_DIR}/core/src)

# The YAML pipeline loader (owner: cfg).
mppi_add_fuzzer(fuzz_config SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_config.cpp
  INSTRUMENT ${_core}/config.cpp ${_core}/nearest_match.cpp ${_core}/yaml_tree.cpp ${_core}/parameters.cpp ${_core}/settings.cpp
  LIBRARIES yaml-cpp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/config RUNS 50000 MAX_LEN 2048 TEST_NAME config_loader)

# The ELF manifest reader (owner: registry).
mppi_add_fuzzer(fuzz_manifest SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_manifest.cpp
  INSTRUMENT ${_core}/manifest_reader.cpp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/manifest RUNS 200000 MAX_LEN 8192 TEST_NAME manifest_reader)

# Other fuzz targets: one CMake file each next to this one (fuzz_<name>.cmake,
# calling mppi_add_fuzzer), so that engineers do not edit the same lines.
file(GLOB _mppi_fuzz_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _mppi_fuzz_parts)
foreach(_part ${_mppi_fuzz_parts})
  include(${_part})
endforeach()
