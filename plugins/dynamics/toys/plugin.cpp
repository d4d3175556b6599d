// Export of the `double_integrator` and `unicycle` dynamics plugins.
#include "toy_dynamics.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::DoubleIntegrator, kDynamics, double_integrator, "1.0.0",
                   "Double integrator in 1-3 dimensions: state [p, v], control acceleration, box bounds");
MPPI_EXPORT_PLUGIN(mppi::plugins::Unicycle, kDynamics, unicycle, "1.0.0",
                   "Unicycle: state [x, y, theta], control [v, omega] (nonlinear toy)");
