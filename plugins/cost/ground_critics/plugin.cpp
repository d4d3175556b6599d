// Export of the ground-robot critics (Nav2 MPPI critic semantics), one cost plugin each.
#include "ground_critics.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::ConstraintCritic, kCost, constraint, "1.0.0",
                   "Nav2 ConstraintCritic: penalises velocities outside vx_min..vx_max, |vy| > vy_max, |wz| > wz_max");
MPPI_EXPORT_PLUGIN(mppi::plugins::GoalCritic, kCost, goal, "1.0.0",
                   "Nav2 GoalCritic: mean distance to the goal, within threshold_to_consider of it");
MPPI_EXPORT_PLUGIN(mppi::plugins::GoalAngleCritic, kCost, goal_angle, "1.0.0",
                   "Nav2 GoalAngleCritic: mean heading error to the goal's heading, within threshold_to_consider");
MPPI_EXPORT_PLUGIN(mppi::plugins::PathFollowCritic, kCost, path_follow, "1.0.0",
                   "Nav2 PathFollowCritic: final pose's distance to the path pose offset_from_furthest ahead");
MPPI_EXPORT_PLUGIN(mppi::plugins::PathAlignCritic, kCost, path_align, "1.0.0",
                   "Nav2 PathAlignCritic: mean distance of the trajectory from the path at equal arc length");
MPPI_EXPORT_PLUGIN(mppi::plugins::PathAngleCritic, kCost, path_angle, "1.0.0",
                   "Nav2 PathAngleCritic: mean angle between the heading and the bearing to a path pose ahead");
MPPI_EXPORT_PLUGIN(mppi::plugins::PreferForwardCritic, kCost, prefer_forward, "1.0.0",
                   "Nav2 PreferForwardCritic: integral of the reverse speed, away from the goal");
MPPI_EXPORT_PLUGIN(mppi::plugins::TwirlingCritic, kCost, twirling, "1.0.0",
                   "Nav2 TwirlingCritic: mean |wz|, away from the goal");
MPPI_EXPORT_PLUGIN(mppi::plugins::VelocityDeadbandCritic, kCost, velocity_deadband, "1.0.0",
                   "Nav2 VelocityDeadbandCritic: integral of the velocities' shortfall below deadband_velocities");
