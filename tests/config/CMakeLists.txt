mppi_add_test(test_config
  SOURCES test_config.cpp test_yaml_tree.cpp test_parameters_apply.cpp
  LIBRARIES yaml-cpp
  LABELS config unit)

# Generator of the section tables in docs/configuration.md (not a test).
add_executable(mppi_config_doc_tables config_doc_tables.cpp)
target_link_libraries(mppi_config_doc_tables PRIVATE mppi_core fmt::fmt)
set_target_properties(mppi_config_doc_tables PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
