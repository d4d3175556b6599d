// Export of the `forest` map source plugin.
#include "forest.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::maps::ForestSource, kMapSource, forest, "1.0.0",
                   "Ground-truth forest of cylinders (the paper's 2D/3D worlds or random), grid and exact geometry");
