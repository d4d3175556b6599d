// Export of the `quadratic_goal` cost plugin.
#include "quadratic_goal.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::QuadraticGoalCost, kCost, quadratic_goal, "1.0.0",
                   "Quadratic distance to a goal state, diagonal Q, optional terminal weight");
