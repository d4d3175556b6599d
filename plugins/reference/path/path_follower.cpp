#include "path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "mppi/mission.hpp"

namespace mppi::plugins {

namespace {

double dist3(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool pose_from_row(const std::vector<double>& row, Pose* out, std::string* error) {
  if (row.size() < 2 || row.size() > 4) {
    *error = fmt::format("a pose has 2 to 4 values (x y [z [yaw]]), got {}", row.size());
    return false;
  }
  for (double v : row)
    if (!std::isfinite(v)) {
      *error = "a pose value is not finite";
      return false;
    }
  const std::array<double, 3> p{row[0], row[1], row.size() > 2 ? row[2] : 0.0};
  *out = Pose::from_yaw(p, row.size() > 3 ? row[3] : 0.0);
  return true;
}

/// Headings along the path for poses given without a yaw: the direction to the next pose.
void fill_headings(std::vector<Pose>* path, const std::vector<bool>& has_yaw) {
  const std::size_t n = path->size();
  for (std::size_t i = 0; i < n; ++i) {
    if (has_yaw[i]) continue;
    const std::size_t a = i + 1 < n ? i : (i > 0 ? i - 1 : i), b = i + 1 < n ? i + 1 : i;
    const auto& pa = (*path)[a].position;
    const auto& pb = (*path)[b].position;
    if (a != b) (*path)[i] = Pose::from_yaw((*path)[i].position, std::atan2(pb[1] - pa[1], pb[0] - pa[0]));
  }
}

}  // namespace

bool read_path_file(const std::string& path, std::vector<Pose>* out, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    *error = fmt::format("{}: cannot open the path file; check the name (relative paths resolve beside the YAML)",
                         path);
    return false;
  }
  std::vector<Pose> poses;
  std::vector<bool> has_yaw;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream in(line);
    std::vector<double> row;
    std::string tok;
    while (in >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != 0) {
        *error = fmt::format("{}:{}: '{}' is not a number", path, n, tok.substr(0, 40));
        return false;
      }
      row.push_back(v);
    }
    if (row.empty()) continue;
    Pose p;
    std::string why;
    if (!pose_from_row(row, &p, &why)) {
      *error = fmt::format("{}:{}: {}", path, n, why);
      return false;
    }
    poses.push_back(p);
    has_yaw.push_back(row.size() == 4);
  }
  if (poses.empty()) {
    *error = fmt::format("{}: the path file holds no pose", path);
    return false;
  }
  fill_headings(&poses, has_yaw);
  *out = std::move(poses);
  return true;
}

void PathProvider::on_declare_parameters(ParameterDeclarer& p) {
  p.add("poses", &poses_param_, Matrix{}).unit("m")
      .describe("the path: rows [x, y], [x, y, z] or [x, y, z, yaw] (headings default to the path's direction)");
  p.add("file", &file_, std::string()).describe("a path file (x y [z [yaw]] per line) instead of `poses`");
  p.add("lookahead", &lookahead_, 1.0).at_least(0.0).unit("m")
      .describe("the goal lies this far along the path beyond the nearest pose");
  p.add("goal_tolerance", &goal_tolerance_, 0.0).at_least(0.0).unit("m")
      .describe("distance to the last pose that completes the path (0: mission.goal_tolerance)");
  p.add("speed_limit", &speed_limit_, 0.0).at_least(0.0).unit("m/s")
      .describe("Reference::speed_limit (0: mission.max_speed)");
  p.add("search_window", &search_window_, 50).range(1, 1000000)
      .describe("poses searched ahead of the last nearest one each cycle");
}

bool PathProvider::on_validate(std::string* error) const {
  if (!poses_param_.empty() && !file_.empty()) {
    *error = "give the path as `poses` or as `file`, not both";
    return false;
  }
  for (std::size_t i = 0; i < poses_param_.size(); ++i) {
    Pose p;
    std::string why;
    if (!pose_from_row(poses_param_[i], &p, &why)) {
      *error = fmt::format("poses[{}]: {}", i, why);
      return false;
    }
  }
  return true;
}

void PathProvider::on_init(const InitContext& ctx) {
  std::vector<Pose> path;
  if (!file_.empty()) {
    std::string f = file_, why;
    if (f[0] != '/' && !ctx.config_dir.empty()) f = ctx.config_dir + "/" + f;
    if (!read_path_file(f, &path, &why)) throw PluginError(why);
  } else {
    std::vector<bool> has_yaw;
    for (const auto& row : poses_param_) {
      Pose p;
      std::string why;
      pose_from_row(row, &p, &why);
      path.push_back(p);
      has_yaw.push_back(row.size() == 4);
    }
    fill_headings(&path, has_yaw);
  }
  tolerance_ = goal_tolerance_ > 0 ? goal_tolerance_ : (ctx.mission ? ctx.mission->goal_tolerance : 0.5);
  const double speed = speed_limit_ > 0 ? speed_limit_ : (ctx.mission ? ctx.mission->max_speed : 1.0);
  ref_.speed_limit = speed;
  initial_ = path;
  adopt(path);
}

void PathProvider::configure(const std::vector<Pose>& path, double lookahead, double tolerance, double speed_limit) {
  lookahead_ = lookahead;
  tolerance_ = tolerance;
  ref_.speed_limit = speed_limit;
  initial_ = path;
  adopt(path);
}

void PathProvider::adopt(const std::vector<Pose>& path) {
  path_ = path;
  arc_.assign(path_.size(), 0.0);
  for (std::size_t i = 1; i < path_.size(); ++i) arc_[i] = arc_[i - 1] + dist3(path_[i - 1].position, path_[i].position);
  index_ = 0;
  complete_ = false;
  ref_.path = path_.empty() ? nullptr : path_.data();
  ref_.path_size = static_cast<int>(path_.size());
  ++ref_.path_version;
  ref_.goal_index = 0;
  ref_.goal_count = path_.empty() ? 0 : 1;
  ref_.goal_orientation = !path_.empty();
  ref_.extension = {};
  if (!path_.empty()) ref_.goal = path_.back();
}

const Reference& PathProvider::update(const ReferenceInput& in) {
  const int n = static_cast<int>(path_.size());
  if (n == 0 || complete_) return ref_;
  // Nearest pose, forward from the last one within the window.
  const int last = std::min(n - 1, index_ + search_window_);
  double best = std::numeric_limits<double>::infinity();
  int best_i = index_;
  for (int i = index_; i <= last; ++i) {
    const double d = dist3(path_[static_cast<std::size_t>(i)].position, in.pose.position);
    if (d < best) { best = d; best_i = i; }
  }
  index_ = best_i;
  // Goal: `lookahead` metres further along the path.
  const double s = arc_[static_cast<std::size_t>(index_)] + lookahead_;
  int g = index_;
  while (g + 1 < n && arc_[static_cast<std::size_t>(g)] < s) ++g;
  ref_.goal = path_[static_cast<std::size_t>(g)];
  ref_.extension[kPathIndex] = static_cast<float>(index_);
  const double total = arc_.back();
  ref_.extension[kPathProgress] = total > 0 ? static_cast<float>(arc_[static_cast<std::size_t>(index_)] / total) : 1.f;
  if (dist3(path_.back().position, in.pose.position) < tolerance_) {
    complete_ = true;
    ref_.goal = path_.back();
    ref_.extension[kPathProgress] = 1.f;
  }
  return ref_;
}

bool PathProvider::set_goal(const Pose& goal, std::string* why) {
  (void)why;
  adopt(std::vector<Pose>{goal});  // a goal is a path of one pose
  return true;
}

bool PathProvider::set_path(const std::vector<Pose>& path, std::string* why) {
  if (path.empty()) {
    if (why) *why = "the path is empty";
    return false;
  }
  for (const auto& p : path)
    for (double v : p.position)
      if (!std::isfinite(v)) {
        if (why) *why = "the path holds a non-finite position";
        return false;
      }
  adopt(path);
  return true;
}

void PathProvider::reset() { adopt(initial_); }

}  // namespace mppi::plugins
