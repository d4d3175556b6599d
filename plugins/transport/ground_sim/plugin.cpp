// Export of the `ground_sim` transport plugin.
#include "ground_sim.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::gsim::GroundSim, kTransport, ground_sim, "1.0.0",
                   "Ground-robot simulator: a motion model with its own parameters, slip, delay, odometry, "
                   "footprint collisions against the exact 2D world");
