// `goal_sequence` reference provider: the mission's goals in order.
//
// The current goal switches to the next one when the estimate comes within
// mission.goal_tolerance of it (and, for a goal given with a yaw, within
// mission.yaw_tolerance of its heading). Parameters:
//   yaw_mode: next_goal (the bearing from the vehicle to the current goal,
//             held within 1 m of it), fixed (mission.start_yaw) or goal (the
//             goal's own yaw when it has one, else the bearing);
//   land, landing_height, landed_tolerance, landed_speed: after the last goal,
//             a landing leg to (goal x, y, landing_height), complete when
//             within landed_tolerance of that height and slower than
//             landed_speed;
//   reference_integral, reference_integral_limit: integral action on the
//             goal position (removes the steady offset an unmodelled constant
//             force leaves).
// Extension values (Reference::extension, by name): landing (1 on the landing
// leg), land_at_end (1 when `land`), landing_height, landed_tolerance,
// landed_speed.
// An external goal (set_goal()) replaces the sequence: the vehicle goes to it
// and holds there, with no landing leg, until the next one.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mppi/mission.hpp"
#include "mppi/reference.hpp"

namespace mppi::plugins {

enum class YawMode { kNextGoal, kFixed, kGoal };

struct GoalSequenceOptions {
  YawMode yaw_mode = YawMode::kNextGoal;
  bool land = false;
  double landing_height = 0.0;
  double landed_tolerance = 0.15;
  double landed_speed = 0.3;
  double reference_integral = 0.0;
  double reference_integral_limit = 2.0;
};

/// The sequencing itself, usable without the plugin machinery; no allocation
/// after construction.
class GoalSequence {
 public:
  enum Extension { kLanding = 0, kLandAtEnd, kLandingHeight, kLandedTolerance, kLandedSpeed, kExtensionCount };
  static std::vector<std::string> extension_names();

  GoalSequence(const MissionSpec& mission, const GoalSequenceOptions& options);
  /// Advances on the current pose (and body-frame velocity when known:
  /// landing completes only when slow; null skips that check).
  const Reference& update(const Pose& pose, const double* velocity = nullptr);
  /// Replaces the sequence by one goal (held, no landing leg).
  void set_goal(const Pose& goal);
  const Reference& reference() const { return ref_; }
  bool landing() const { return landing_; }
  bool complete() const { return complete_; }
  int goal_index() const { return index_; }
  int goal_count() const { return static_cast<int>(mission_.goals.size()); }

 private:
  void start();
  void set_goal_index(int i, const double* position);
  void update_yaw(const double* position);
  void integrate(const double* position);
  bool reached(const Pose& pose) const;
  void set_landing(bool on);
  MissionSpec mission_;
  MissionSpec initial_;
  GoalSequenceOptions opt_;
  Reference ref_;
  std::array<double, 3> target_{0, 0, 0};  ///< goal position before the integral offset
  double yaw_ = 0.0;
  int index_ = 0;
  bool landing_ = false;
  bool complete_ = false;
  bool external_ = false;
  std::array<double, 3> offset_{0.0, 0.0, 0.0};
};

class GoalSequenceProvider : public ReferenceProvider {
 public:
  std::vector<std::string> extension_names() const override { return GoalSequence::extension_names(); }
  const Reference& update(const ReferenceInput& in) override;
  const Reference& current() const override;
  bool set_goal(const Pose& goal, std::string* why) override;
  bool complete() const override { return seq_ && seq_->complete(); }
  void reset() override;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  void on_init(const InitContext& ctx) override;

 private:
  GoalSequenceOptions opt_;
  std::string yaw_mode_ = "next_goal";
  MissionSpec mission_;
  std::unique_ptr<GoalSequence> seq_;
  Reference idle_;
};

}  // namespace mppi::plugins
