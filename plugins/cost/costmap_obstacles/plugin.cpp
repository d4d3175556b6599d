// Export of the `obstacles` cost (Nav2 MPPI ObstaclesCritic on a costmap).
#include "mppi/abi.hpp"
#include "obstacles.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::ObstaclesCost, kCost, obstacles, "1.0.0",
                   "Nav2 ObstaclesCritic on an inflated costmap (pipeline map and/or map_server file): collisions, "
                   "critical margin, repulsion, trajectory weight");
MPPI_EXPORT_PLUGIN(mppi::plugins::CostCriticCost, kCost, cost_critic, "1.0.0",
                   "Nav2 CostCritic on an inflated costmap (pipeline map and/or map_server file): collisions, "
                   "critical cost near obstacles, the cells' values away from the goal");
