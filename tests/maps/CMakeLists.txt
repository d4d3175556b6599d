# The voxel grid (core) and the map plugins loaded through the registry. Each
# map source's own tests are in its folder (plugins/map_source/<name>/tests).
mppi_add_test(test_voxel_grid SOURCES test_voxel_grid.cpp LIBRARIES fmt::fmt mppi_world LABELS maps unit)

# Fuzz target for VoxelGrid::parse (tests/fuzz/fuzz_grid.cpp), unless
# tests/fuzz registered it already: a corpus replay test with any compiler,
# the libFuzzer binary with MPPI_FUZZ=ON and clang.
set(_fuzz_dir ${CMAKE_SOURCE_DIR}/tests/fuzz)
if(NOT TARGET fuzz_grid_replay AND EXISTS ${_fuzz_dir}/replay_main.cpp)
  add_executable(fuzz_grid_replay ${_fuzz_dir}/fuzz_grid.cpp ${_fuzz_dir}/replay_main.cpp)
  target_link_libraries(fuzz_grid_replay PRIVATE mppi_core)
  set_target_properties(fuzz_grid_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/fuzz)
  add_test(NAME fuzz_grid_corpus COMMAND fuzz_grid_replay ${_fuzz_dir}/corpus/grid)
  set_tests_properties(fuzz_grid_corpus PROPERTIES LABELS "fuzz;maps;unit")
endif()
if(NOT TARGET fuzz_grid AND MPPI_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # VoxelGrid's reader is compiled into the fuzzer so that it is instrumented.
  add_executable(fuzz_grid ${_fuzz_dir}/fuzz_grid.cpp ${CMAKE_SOURCE_DIR}/core/src/voxel_grid.cpp)
  target_include_directories(fuzz_grid PRIVATE ${CMAKE_SOURCE_DIR}/core/include)
  target_compile_definitions(fuzz_grid PRIVATE EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES})
  target_compile_options(fuzz_grid PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
  target_link_options(fuzz_grid PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_grid PRIVATE fmt::fmt)
  set_target_properties(fuzz_grid PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/fuzz)
  # Bounded run (a fixed number of inputs) on a copy of the seed corpus.
  add_test(NAME fuzz.grid_reader
    COMMAND sh -c "rm -rf fuzz_grid_corpus && cp -r '${_fuzz_dir}/corpus/grid' fuzz_grid_corpus && '$<TARGET_FILE:fuzz_grid>' -runs=200000 -seed=1 -max_len=4096 -rss_limit_mb=2048 fuzz_grid_corpus"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz.grid_reader PROPERTIES LABELS "fuzz;maps" TIMEOUT 600)
endif()

# The plugin libraries themselves, loaded through the registry.
mppi_add_test(test_map_plugins SOURCES test_map_plugins.cpp LABELS maps unit)
add_dependencies(test_map_plugins mppi_map_source_forest mppi_map_source_basic)

# Timings of the map code, run by hand (docs/maps.md): not a test.
add_executable(mppi_maps_bench bench_maps.cpp)
target_link_libraries(mppi_maps_bench PRIVATE mppi_map_source_basic_objs mppi_map_source_forest_objs)
