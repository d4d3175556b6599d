// Mission completion (MissionProgress) and the primitives file; see
// mppi/world/progress.hpp and mppi/world/geometry.hpp.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "mppi/world/geometry.hpp"
#include "mppi/world/progress.hpp"

namespace mppi {

namespace {
double dist3(const double* a, const std::array<double, 3>& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}
}  // namespace

bool write_primitives(const WorldGeometry& geometry, const std::string& path, std::string* error) {
  std::ofstream f(path, std::ios::trunc);
  for (const auto& line : geometry.primitives()) f << line << "\n";
  f.flush();
  if (!f) {
    if (error) *error = "cannot write '" + path + "'";
    return false;
  }
  return true;
}

MissionProgress::MissionProgress(const MissionSpec& spec)
    : tolerance_(spec.goal_tolerance), yaw_tolerance_(spec.yaw_tolerance) {
  std::array<double, 3> a = spec.start_position;
  legs_.reserve(spec.goals.size());
  for (const auto& g : spec.goals) {
    Leg leg;
    leg.a = a;
    leg.b = g.position;
    leg.has_yaw = g.has_yaw;
    leg.yaw = g.yaw;
    const double dx = g.position[0] - a[0], dy = g.position[1] - a[1], dz = g.position[2] - a[2];
    leg.length = std::sqrt(dx * dx + dy * dy + dz * dz);
    total_ += leg.length;
    legs_.push_back(leg);
    a = g.position;
  }
}

void MissionProgress::add(const double* position) { add(position, nullptr); }

void MissionProgress::add(const Pose& pose) {
  const double yaw = pose.yaw();
  add(pose.position.data(), &yaw);
}

void MissionProgress::add(const double* position, const double* yaw) {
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
    const bool heading_ok = !leg.has_yaw || (yaw && std::fabs(std::remainder(*yaw - leg.yaw, 2.0 * M_PI)) < yaw_tolerance_);
    if (dist3(position, leg.b) < tolerance_ && heading_ok) {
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
