// Export of the `fault_injection` transport decorator and the `fault_map_stall` map-source decorator.
#include "fault_injection.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::FaultInjector, kTransport, fault_injection, "1.0.0",
                   "transport decorator: dropouts, late, reordered, duplicate and NaN states, clock jumps, exceptions");
MPPI_EXPORT_PLUGIN(mppi::plugins::MapStallInjector, kMapSource, fault_map_stall, "1.0.0",
                   "map-source decorator: map update stalls on the fault_injection schedule");
