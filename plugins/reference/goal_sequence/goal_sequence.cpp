#include "goal_sequence.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace mppi::plugins {

namespace {

/// Below this horizontal distance to the goal the bearing is ill-defined:
/// keep the previous desired yaw instead of spinning on the spot.
constexpr double kYawHoldDistance = 1.0;

double dist3(const double* a, const std::array<double, 3>& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

std::vector<std::string> GoalSequence::extension_names() {
  return {"landing", "land_at_end", "landing_height", "landed_tolerance", "landed_speed"};
}

GoalSequence::GoalSequence(const MissionSpec& mission, const GoalSequenceOptions& options)
    : mission_(mission), initial_(mission), opt_(options) {
  mission_.goals.reserve(std::max<std::size_t>(1, mission_.goals.size()));
  start();
}

void GoalSequence::start() {
  mission_ = initial_;
  ref_ = Reference{};
  ref_.speed_limit = mission_.max_speed;
  ref_.goal_count = static_cast<int>(mission_.goals.size());
  ref_.extension[kLandAtEnd] = opt_.land ? 1.f : 0.f;
  ref_.extension[kLandingHeight] = static_cast<float>(opt_.landing_height);
  ref_.extension[kLandedTolerance] = static_cast<float>(opt_.landed_tolerance);
  ref_.extension[kLandedSpeed] = static_cast<float>(opt_.landed_speed);
  yaw_ = mission_.start_yaw;
  index_ = 0;
  landing_ = complete_ = external_ = false;
  offset_ = {0.0, 0.0, 0.0};
  const double* start = mission_.start_position.data();
  if (mission_.goals.empty()) {
    // Nothing to go to: land where we are, or we are done already.
    target_ = mission_.start_position;
    if (opt_.land) {
      set_landing(true);
    } else {
      complete_ = true;
    }
    ref_.goal = Pose::from_yaw(target_, yaw_);
    return;
  }
  set_goal_index(0, start);
}

void GoalSequence::set_landing(bool on) {
  landing_ = on;
  ref_.extension[kLanding] = on ? 1.f : 0.f;
  if (on) {
    target_[2] = opt_.landing_height;  // (last goal x, y, ground)
    ref_.goal.position[2] = opt_.landing_height;
    ref_.goal_orientation = false;
  }
}

void GoalSequence::update_yaw(const double* position) {
  const MissionGoal* g = mission_.goals.empty() ? nullptr : &mission_.goals[static_cast<std::size_t>(index_)];
  if (opt_.yaw_mode == YawMode::kFixed) {
    yaw_ = mission_.start_yaw;
  } else if (opt_.yaw_mode == YawMode::kGoal && g && g->has_yaw && !landing_) {
    yaw_ = g->yaw;
  } else if (!landing_ && !external_) {  // the heading is held on the landing leg and at an external goal
    const double dx = ref_.goal.position[0] - position[0];
    const double dy = ref_.goal.position[1] - position[1];
    if (std::hypot(dx, dy) >= kYawHoldDistance) yaw_ = std::atan2(dy, dx);
  }
  ref_.goal.orientation = Pose::from_yaw(ref_.goal.position, yaw_).orientation;
}

void GoalSequence::integrate(const double* position) {
  const double k = opt_.reference_integral;
  if (!(k > 0.0) || mission_.goals.empty() || complete_) return;
  const double lim = opt_.reference_integral_limit;
  for (int i = 0; i < 3; ++i) {
    offset_[i] = std::clamp(offset_[i] + k * (target_[i] - position[i]), -lim, lim);
    ref_.goal.position[i] = target_[i] + offset_[i];
  }
}

void GoalSequence::set_goal_index(int i, const double* position) {
  index_ = i;
  const MissionGoal& g = mission_.goals[static_cast<std::size_t>(i)];
  ref_.goal_index = i;
  target_ = g.position;
  ref_.goal.position = g.position;
  ref_.goal_orientation = g.has_yaw;
  set_landing(false);
  update_yaw(position);
}

bool GoalSequence::reached(const Pose& pose) const {
  const MissionGoal& g = mission_.goals[static_cast<std::size_t>(index_)];
  if (dist3(pose.position.data(), g.position) >= mission_.goal_tolerance) return false;
  return !g.has_yaw || std::fabs(wrap(pose.yaw() - g.yaw)) < mission_.yaw_tolerance;
}

const Reference& GoalSequence::update(const Pose& pose, const double* velocity) {
  if (complete_ || external_) return ref_;
  const double* position = pose.position.data();
  const int n = goal_count();
  if (!landing_) {
    // Several goals may lie within tolerance of each other: switch as far as
    // the pose allows in one call.
    while (!landing_ && !complete_ && reached(pose)) {
      if (index_ + 1 < n) {
        set_goal_index(index_ + 1, position);
      } else if (opt_.land) {
        set_landing(true);
      } else {
        complete_ = true;
      }
    }
    integrate(position);
    update_yaw(position);
  } else if (!complete_) {
    integrate(position);  // towards (goal x, y, landing height)
  }
  if (landing_ && !complete_) {
    bool slow = true;
    if (velocity != nullptr) {
      const double v2 = velocity[0] * velocity[0] + velocity[1] * velocity[1] + velocity[2] * velocity[2];
      slow = v2 < opt_.landed_speed * opt_.landed_speed;
    }
    if (std::fabs(position[2] - opt_.landing_height) < opt_.landed_tolerance && slow) complete_ = true;
  }
  return ref_;
}

void GoalSequence::set_goal(const Pose& goal) {
  external_ = true;
  complete_ = false;
  set_landing(false);
  target_ = goal.position;
  ref_.goal.position = goal.position;
  if (opt_.yaw_mode == YawMode::kGoal) {
    yaw_ = goal.yaw();
    ref_.goal_orientation = true;
  } else {
    ref_.goal_orientation = false;  // the heading held so far stays
  }
  ref_.goal.orientation = Pose::from_yaw(goal.position, yaw_).orientation;
}

// ---------------------------------------------------------------- the plugin

void GoalSequenceProvider::on_declare_parameters(ParameterDeclarer& p) {
  const GoalSequenceOptions d;
  p.add("yaw_mode", &yaw_mode_, std::string("next_goal")).choices({"next_goal", "fixed", "goal"})
      .describe("desired heading: bearing to the current goal, mission.start_yaw, or the goal's own yaw");
  p.add("land", &opt_.land, d.land).describe("after the last goal, descend to landing_height and land");
  p.add("landing_height", &opt_.landing_height, d.landing_height).unit("m").describe("ground level for landing");
  p.add("landed_tolerance", &opt_.landed_tolerance, d.landed_tolerance).positive().unit("m")
      .describe("|z - landing_height| below this counts as landed");
  p.add("landed_speed", &opt_.landed_speed, d.landed_speed).positive().unit("m/s")
      .describe("and speed below this counts as landed");
  p.add("reference_integral", &opt_.reference_integral, d.reference_integral).range(0.0, 1.0)
      .describe("integral action: fraction of the position error added to the goal offset per control "
                "cycle (0 = off)");
  p.add("reference_integral_limit", &opt_.reference_integral_limit, d.reference_integral_limit).at_least(0.0)
      .unit("m").describe("bound of the integral offset per axis");
}

void GoalSequenceProvider::on_init(const InitContext& ctx) {
  if (!ctx.mission) throw PluginError("goal_sequence needs a mission: section (start, goals) in the YAML");
  opt_.yaw_mode = yaw_mode_ == "fixed" ? YawMode::kFixed : yaw_mode_ == "goal" ? YawMode::kGoal : YawMode::kNextGoal;
  mission_ = *ctx.mission;
  seq_ = std::make_unique<GoalSequence>(mission_, opt_);
}

const Reference& GoalSequenceProvider::update(const ReferenceInput& in) {
  if (!seq_) return idle_;
  return seq_->update(in.pose, in.has_velocity ? in.velocity.data() : nullptr);
}

const Reference& GoalSequenceProvider::current() const { return seq_ ? seq_->reference() : idle_; }

bool GoalSequenceProvider::set_goal(const Pose& goal, std::string* why) {
  if (!seq_) {
    if (why) *why = "goal_sequence is not initialised";
    return false;
  }
  seq_->set_goal(goal);
  return true;
}

void GoalSequenceProvider::reset() {
  if (seq_) seq_ = std::make_unique<GoalSequence>(mission_, opt_);
}

}  // namespace mppi::plugins
