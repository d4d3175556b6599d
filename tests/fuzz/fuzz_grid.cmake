# VoxelGrid::load / parse (owner: maps). Registered here when tests/fuzz
# provides mppi_add_fuzzer(); otherwise tests/maps/CMakeLists.txt does it.
if(COMMAND mppi_add_fuzzer)
  mppi_add_fuzzer(fuzz_grid SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_grid.cpp CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/grid)
endif()
