int mppi_test_plain_library_function(void) { return 42; }
