// Export of the `global_planner` reference provider.
#include "global_planner.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::GlobalPlanner, kReference, global_planner, "1.0.0",
                   "grid path (A* or Theta*) on the inflated costmap of the pipeline's map, from the vehicle to "
                   "each mission goal; replans on map changes and stalls");
