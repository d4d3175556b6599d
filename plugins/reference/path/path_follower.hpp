// `path` reference provider: a path of poses to follow.
//
// The path comes from the parameters (`poses: [[x, y, z, yaw], ...]`, rows of
// 2 to 4 values as mission goals), from a text file (`file`: one pose per
// line, "x y [z [yaw]]" separated by spaces or commas, '#' comments), or from
// the transport (set_path(), e.g. a nav_msgs/Path); a path from the transport
// replaces the current one. Every cycle the provider finds the pose nearest
// to the vehicle, searching forward from the last one (no going back along
// the path) within `search_window` poses, and puts the goal `lookahead`
// metres further along the path (the path's end at most). The Reference holds
// the whole path; the run is complete when the vehicle is within
// mission.goal_tolerance (or `goal_tolerance`) of the last pose.
// Extension values: path_index (index of the nearest pose), path_progress
// (fraction of the path's length behind the vehicle, 0..1).
#pragma once

#include <string>
#include <vector>

#include "mppi/parameters.hpp"
#include "mppi/reference.hpp"

namespace mppi::plugins {

/// Reads a path file; false + one-line reason ("<file>:<line>: ...").
bool read_path_file(const std::string& path, std::vector<Pose>* out, std::string* error);

class PathProvider : public ReferenceProvider {
 public:
  enum Extension { kPathIndex = 0, kPathProgress, kExtensionCount };
  std::vector<std::string> extension_names() const override { return {"path_index", "path_progress"}; }
  const Reference& update(const ReferenceInput& in) override;
  const Reference& current() const override { return ref_; }
  bool set_goal(const Pose& goal, std::string* why) override;
  bool set_path(const std::vector<Pose>& path, std::string* why) override;
  bool complete() const override { return complete_; }
  void reset() override;

  /// Direct use (tests): the path and the following settings.
  void configure(const std::vector<Pose>& path, double lookahead, double tolerance, double speed_limit);

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void adopt(const std::vector<Pose>& path);
  Matrix poses_param_;
  std::string file_;
  double lookahead_ = 1.0;
  double goal_tolerance_ = 0.0;  ///< 0: mission.goal_tolerance
  double speed_limit_ = 0.0;     ///< 0: mission.max_speed
  int search_window_ = 50;
  double tolerance_ = 0.5;
  std::vector<Pose> initial_;
  std::vector<Pose> path_;
  std::vector<double> arc_;  ///< cumulative length at each pose
  Reference ref_;
  int index_ = 0;
  bool complete_ = false;
};

}  // namespace mppi::plugins
