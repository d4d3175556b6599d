if(TARGET mppi_simulator_objs)
  mppi_add_test(test_simulator SOURCES test_simulator.cpp LIBRARIES mppi_simulator_objs LABELS simulator unit)
endif()
