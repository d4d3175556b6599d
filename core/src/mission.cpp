// Mission logic: goal sequencing (MissionTracker) and BOARR-style completion
// (MissionProgress). See mppi/mission.hpp.
#include "mppi/mission.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {

namespace {

/// Below this horizontal distance to the goal the bearing is ill-defined:
/// keep the previous desired yaw instead of spinning on the spot.
constexpr double kYawHoldDistance = 1.0;

double dist3(const double* a, const std::array<double, 3>& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

// ---------------------------------------------------------------------------
// MissionTracker

MissionTracker::MissionTracker(const MissionSpec& spec) : spec_(spec) {
  ref_.max_speed = spec_.max_speed;
  ref_.yaw = spec_.start_yaw;
  const double* start = spec_.start_position.data();
  if (spec_.goals.empty()) {
    // Nothing to fly to: land where we are, or we are done already.
    ref_.position = spec_.start_position;
    ref_.next_position = spec_.start_position;
    ref_.goal_index = 0;
    if (spec_.land) {
      landing_ = true;
      ref_.landing = true;
      ref_.position[2] = spec_.landing_height;
      ref_.next_position = ref_.position;
    } else {
      complete_ = true;
    }
    return;
  }
  set_goal(0, start);
}

void MissionTracker::update_yaw(const double* position) {
  if (spec_.yaw_mode == "fixed") {
    ref_.yaw = spec_.start_yaw;
    return;
  }
  if (landing_) return;  // keep the heading held when the last goal was reached
  const double dx = ref_.position[0] - position[0];
  const double dy = ref_.position[1] - position[1];
  if (std::hypot(dx, dy) < kYawHoldDistance) return;  // keep the previous yaw
  ref_.yaw = std::atan2(dy, dx);
}

void MissionTracker::integrate(const double* position) {
  const double k = spec_.reference_integral;
  if (!(k > 0.0) || spec_.goals.empty() || complete_) return;
  const std::array<double, 3>& g = spec_.goals[static_cast<std::size_t>(index_)];
  const double lim = spec_.reference_integral_limit;
  for (int i = 0; i < 3; ++i) {
    const double target = (landing_ && i == 2) ? spec_.landing_height : g[i];
    offset_[i] = std::clamp(offset_[i] + k * (target - position[i]), -lim, lim);
    ref_.position[i] = target + offset_[i];
  }
}

void MissionTracker::set_goal(int i, const double* position) {
  const int n = goal_count();
  index_ = i;
  ref_.goal_index = i;
  ref_.position = spec_.goals[static_cast<std::size_t>(i)];
  ref_.next_position = (i + 1 < n) ? spec_.goals[static_cast<std::size_t>(i + 1)] : ref_.position;
  ref_.landing = false;
  update_yaw(position);
}

const Reference& MissionTracker::update(const double* position, const double* velocity) {
  if (complete_) return ref_;
  const int n = goal_count();
  if (!landing_) {
    // Several goals may lie within tolerance of each other: switch as far as
    // the position allows in one call.
    while (!landing_ && !complete_ &&
           dist3(position, spec_.goals[static_cast<std::size_t>(index_)]) < spec_.goal_tolerance) {
      if (index_ + 1 < n) {
        set_goal(index_ + 1, position);
      } else if (spec_.land) {
        landing_ = true;
        ref_.landing = true;
        ref_.position[2] = spec_.landing_height;  // (last goal x, y, ground)
        ref_.next_position = ref_.position;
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
      const double v2 = velocity[0] * velocity[0] + velocity[1] * velocity[1] +
                        velocity[2] * velocity[2];
      slow = v2 < spec_.landed_speed * spec_.landed_speed;
    }
    if (std::fabs(position[2] - spec_.landing_height) < spec_.landed_tolerance && slow) {
      complete_ = true;
    }
  }
  return ref_;
}

void MissionTracker::override_goal(const std::array<double, 3>& goal) {
  if (spec_.goals.empty()) {
    spec_.goals.push_back(goal);  // rare, outside the control loop's steady state
    index_ = 0;
  } else {
    spec_.goals[static_cast<std::size_t>(index_)] = goal;
  }
  landing_ = false;
  complete_ = false;
  const double yaw = ref_.yaw;
  const double here[3] = {goal[0], goal[1], goal[2]};  // position unknown here: keep the yaw
  set_goal(index_, here);
  ref_.yaw = yaw;
}

// ---------------------------------------------------------------------------
// MissionProgress

MissionProgress::MissionProgress(const MissionSpec& spec) : tolerance_(spec.goal_tolerance) {
  std::array<double, 3> a = spec.start_position;
  legs_.reserve(spec.goals.size());
  for (const auto& g : spec.goals) {
    Leg leg;
    leg.a = a;
    leg.b = g;
    const double dx = g[0] - a[0], dy = g[1] - a[1], dz = g[2] - a[2];
    leg.length = std::sqrt(dx * dx + dy * dy + dz * dz);
    total_ += leg.length;
    legs_.push_back(leg);
    a = g;
  }
}

void MissionProgress::add(const double* position) {
  const int n = static_cast<int>(legs_.size());
  while (reached_ < n) {
    const Leg& leg = legs_[static_cast<std::size_t>(reached_)];
    if (leg.length > 0.0) {
      double s = 0.0;
      for (int i = 0; i < 3; ++i) s += (position[i] - leg.a[i]) * (leg.b[i] - leg.a[i]);
      // Progress along the leg, but never more than the distance closed towards
      // its goal: hovering beside (or past) an unreached goal is not 100 %.
      s = std::min(s / leg.length, leg.length - dist3(position, leg.b));
      best_on_leg_ = std::max(best_on_leg_, std::clamp(s, 0.0, leg.length));
    }
    if (dist3(position, leg.b) < tolerance_) {
      ++reached_;
      best_on_leg_ = 0.0;
      continue;  // the next goal may be within tolerance as well
    }
    break;
  }
}

double MissionProgress::percent() const {
  const int n = static_cast<int>(legs_.size());
  if (reached_ >= n) return 100.0;
  if (total_ <= 0.0) return 0.0;
  double done = 0.0;
  for (int i = 0; i < reached_; ++i) done += legs_[static_cast<std::size_t>(i)].length;
  done += best_on_leg_;
  return std::min(100.0, 100.0 * done / total_);
}

}  // namespace mppi
