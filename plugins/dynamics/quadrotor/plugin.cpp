// Export of the `quadrotor` dynamics plugin.
#include "quadrotor_dynamics.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::QuadrotorDynamics, kDynamics, quadrotor, "1.0.0",
                   "The paper's 12-state quadrotor (ZXY Euler, u = [F, tau]), rotor-speed-space clamping");
