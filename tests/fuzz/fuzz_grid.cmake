# VoxelGrid::load / parse (owner: maps).
mppi_add_fuzzer(fuzz_grid SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_grid.cpp CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/grid)
