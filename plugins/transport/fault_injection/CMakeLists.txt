# `fault_injection` (transport decorator) and `fault_map_stall` (map-source
# decorator): deterministic faults for soak tests (mppi_run --faults).
mppi_add_plugin(mppi_transport_fault_injection SOURCES fault_injection.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES fmt::fmt)
