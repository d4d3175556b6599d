// Export of the `quadrotor_navigation` cost plugin.
#include "quadrotor_navigation.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::QuadrotorNavigationCost, kCost, quadrotor_navigation, "1.0.0",
                   "The paper's quadrotor navigation cost: goal term with the Q switch, C1 collisions, C2 limits");
