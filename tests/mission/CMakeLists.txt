mppi_add_test(test_mission SOURCES test_mission.cpp LABELS mission unit)
