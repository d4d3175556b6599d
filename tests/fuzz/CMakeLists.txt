# Fuzz targets (libFuzzer) and their corpus replays.
#
# mppi_add_fuzzer(<name> SOURCES <files...> [LIBRARIES <libs...>] [CORPUS <dir>])
#   <files> define `extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t)`.
#   - MPPI_FUZZ=ON (clang): builds the libFuzzer binary build/tests/fuzz/<name>
#     (-fsanitize=fuzzer,address,undefined). For coverage inside mppi_core too,
#     configure with -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link. Run e.g.
#       build-fuzz/tests/fuzz/fuzz_config -max_total_time=300 tests/fuzz/corpus/config
#   - always: builds <name>_replay (the same source with replay_main.cpp, any
#     compiler) and registers the ctest `<name>_corpus`, which feeds every file
#     of CORPUS through the target once: a regression test for found inputs.
#     Commit a crashing input into the corpus once it is fixed.
function(mppi_add_fuzzer name)
  cmake_parse_arguments(F "" "CORPUS" "SOURCES;LIBRARIES" ${ARGN})
  set(_out ${CMAKE_BINARY_DIR}/tests/fuzz)
  if(MPPI_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(${name} ${F_SOURCES})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE mppi_core ${F_LIBRARIES})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/tests)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_out})
  endif()
  add_executable(${name}_replay ${F_SOURCES} ${CMAKE_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE mppi_core ${F_LIBRARIES})
  target_include_directories(${name}_replay PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/tests)
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_out})
  if(F_CORPUS)
    add_test(NAME ${name}_corpus COMMAND ${name}_replay ${F_CORPUS})
    set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz;unit")
  endif()
endfunction()

if(MPPI_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "MPPI_FUZZ=ON needs clang (libFuzzer): only the corpus replays are built")
endif()

mppi_add_fuzzer(fuzz_config SOURCES fuzz_config.cpp CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/config)

# Other fuzz targets: one CMake file each, next to this one (fuzz_<name>.cmake),
# so that engineers do not edit the same lines.
file(GLOB _mppi_fuzz_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _mppi_fuzz_parts)
foreach(_part ${_mppi_fuzz_parts})
  include(${_part})
endforeach()
