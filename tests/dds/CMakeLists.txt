# DDS transport tests: loopback only (each test its own domain id).
if(NOT MPPI_WITH_DDS)
  return()
endif()
mppi_add_test(test_dds_transport SOURCES test_dds_transport.cpp LIBRARIES mppi_dds_node LABELS dds)
add_dependencies(test_dds_transport mppi_transport_dds)
