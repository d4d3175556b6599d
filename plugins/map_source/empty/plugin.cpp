// Export of the `empty` map source plugin.
#include "empty_map.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::EmptyMap, kMapSource, empty, "1.0.0",
                   "all-free occupancy grid of the declared size, resolution and origin");
