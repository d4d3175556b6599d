// Export of the `ground_world` and `lidar` map source plugins.
#include "ground_maps.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::maps::GroundWorldSource, kMapSource, ground_world, "1.0.0",
                   "Ground-robot world: obstacle file, random forest or map_server map; one-layer grid and exact 2D geometry");
MPPI_EXPORT_PLUGIN(mppi::maps::LidarSource, kMapSource, lidar, "1.0.0",
                   "Partially observable ground map: starts unknown, filled by a simulated 2D LiDAR against the exact world");
