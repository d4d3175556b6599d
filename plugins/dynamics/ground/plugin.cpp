// Export of the ground dynamics plugins: diff_drive, omni, ackermann, diff_drive_wheels.
#include "ground_dynamics.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::DiffDriveDynamics, kDynamics, diff_drive, "1.0.0",
                   "Differential drive: state [x, y, theta] (+ reached vx, wz), control [vx, wz]; limits, lag, delay");
MPPI_EXPORT_PLUGIN(mppi::plugins::OmniDynamics, kDynamics, omni, "1.0.0",
                   "Omnidirectional base: state [x, y, theta] (+ reached vx, vy, wz), control [vx, vy, wz]");
MPPI_EXPORT_PLUGIN(mppi::plugins::AckermannDynamics, kDynamics, ackermann, "1.0.0",
                   "Ackermann (bicycle) base: control [vx, steer] or [vx, kappa], min turning radius, reverse switch");
MPPI_EXPORT_PLUGIN(mppi::plugins::DiffDriveWheelsDynamics, kDynamics, diff_drive_wheels, "1.0.0",
                   "Differential drive in wheel speeds: control [wl, wr], theta' = r/L (wl - wr)");
