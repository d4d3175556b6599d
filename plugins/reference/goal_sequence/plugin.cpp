#include "goal_sequence.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::GoalSequenceProvider, kReference, goal_sequence, "1.0.0",
                   "the mission's goals in order, with a tolerance, a yaw rule and an optional landing leg");
