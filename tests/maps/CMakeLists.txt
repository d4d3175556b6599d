# Voxel grid and map sources (plugins are compiled into the tests directly).
mppi_add_test(test_voxel_grid SOURCES test_voxel_grid.cpp LIBRARIES fmt::fmt LABELS maps unit)
