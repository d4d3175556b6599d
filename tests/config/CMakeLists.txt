mppi_add_test(test_config
  SOURCES test_config.cpp test_yaml_tree.cpp test_parameters_apply.cpp
  LIBRARIES yaml-cpp
  LABELS config unit)
