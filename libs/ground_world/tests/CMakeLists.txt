# Tests of mppi_ground_world (suites GroundWorld*; ctest -R GroundWorld).
mppi_add_test(test_ground_world
  SOURCES test_shapes.cpp test_world2d.cpp test_obstacle_file.cpp test_forest.cpp test_rasterize.cpp
          test_lidar.cpp
  LIBRARIES mppi_ground_world LABELS maps unit)
