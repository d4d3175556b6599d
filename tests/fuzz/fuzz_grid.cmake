# VoxelGrid::load / parse, the MPPIGRID 1 reader (owner: maps). Registered here
# when tests/fuzz provides mppi_add_fuzzer(); otherwise tests/maps does it.
if(COMMAND mppi_add_fuzzer)
  mppi_add_fuzzer(fuzz_grid SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_grid.cpp
    INSTRUMENT ${CMAKE_SOURCE_DIR}/core/src/voxel_grid.cpp
    LIBRARIES fmt::fmt
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/grid RUNS 200000 MAX_LEN 4096 TEST_NAME grid_reader)
endif()
