mppi_add_test(test_executive SOURCES test_executive.cpp LIBRARIES nlohmann_json::nlohmann_json
              LABELS executive threads)
