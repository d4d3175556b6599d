// Export of the `guidance` reference provider.
#include "guidance.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::Guidance, kReference, guidance, "1.0.0",
                   "global path (A* or Theta*) through the controller's 3D map to each mission goal, a carrot along "
                   "it for the costs, replanned off the loop's critical path; stall detection and recoveries");
