// Export of the `simulator` transport plugin.
#include "simulator.hpp"

MPPI_EXPORT_PLUGIN(mppi::sim::Simulator, kTransport, simulator, "1.0.0",
                   "Built-in quadrotor world: 500 Hz true plant with motor lag, rotor drag, wind, model "
                   "error, noisy sensors + estimator, delayed commands, collisions, metrics, trajectory.csv");
