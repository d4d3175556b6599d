mppi_add_test(test_executive SOURCES test_executive.cpp test_runtime_parameters.cpp LIBRARIES nlohmann_json::nlohmann_json
              LABELS executive threads)
