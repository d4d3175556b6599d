// `global_planner` reference provider (global_planner.hpp).
#include "global_planner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "mppi/costmap2d/occupancy.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi::plugins {

using namespace costmap2d;

namespace {

double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

void GlobalPlanner::on_declare_parameters(ParameterDeclarer& p) {
  p.add("algorithm", &algorithm_, std::string("astar"))
      .choices({"astar", "theta_star", "hybrid_astar"})
      .describe(
          "A* on the 8-connected grid, Theta* (any-angle), or Hybrid-A* (a car-like robot: arcs of "
          "min_turning_radius forwards and, with allow_reverse, backwards; the path's poses carry the "
          "robot's heading)");
  p.add("cost_penalty", &cost_penalty_, 3.0)
      .at_least(0.0)
      .describe("weight of the cells' costs in a move's cost (0: shortest path)");
  p.add("lethal_cost", &lethal_cost_, 253)
      .range(1, 254)
      .describe(
          "cells at or above this value are obstacles to the path (253: the robot's centre stays out of "
          "the inscribed zone)");
  p.add("unknown_space", &unknown_space_, std::string("forbidden"))
      .choices({"free", "costly", "forbidden"})
      .describe("how the path treats unknown cells: as free, at unknown_cost, or not at all");
  p.add("unknown_cost", &unknown_cost_, 200).range(0, 252).describe("value of an unknown cell (unknown_space: costly)");
  p.add("max_expansions", &max_expansions_, 200000)
      .range(1, 1 << 30)
      .describe(
          "most nodes one plan expands (the time budget inside update()); a plan that runs out keeps the "
          "previous path and is tried again at the next trigger");
  p.add("inflation_radius", &inflation_radius_, 0.55)
      .at_least(0.0)
      .unit("m")
      .describe("inflation radius of the planning costmap (Nav2 inflation layer)");
  p.add("cost_scaling_factor", &cost_scaling_factor_, 10.0)
      .at_least(0.0)
      .unit("1/m")
      .describe("exponential decay of the inflation cost (Nav2 inflation layer)");
  p.add("inscribed_radius", &inscribed_radius_, 0.0)
      .at_least(0.0)
      .unit("m")
      .describe("the robot's inscribed radius: cells this close to an obstacle are INSCRIBED (253)");
  p.add("stall_time", &stall_time_, 5.0)
      .at_least(0.0)
      .unit("s")
      .describe("replan when the vehicle has not come stall_distance closer to the goal for this long (0: never)");
  p.add("stall_distance", &stall_distance_, 0.2).at_least(0.0).unit("m").describe("progress that counts (stall_time)");
  p.add("replan_period", &replan_period_, 0.0).at_least(0.0).unit("s").describe("replan this often (0: never)");
  p.add("replan_on_map_change", &replan_on_map_change_, true)
      .describe("replan whenever the pipeline's map changed (VoxelGrid::version())");
  p.add("path_capacity", &path_capacity_, 1024)
      .range(2, 1 << 20)
      .describe(
          "most poses of the published path (a longer plan is thinned evenly); at most "
          "controller.reference_path_capacity for the CUDA backend");
  p.add("start_search_radius", &start_search_radius_, 0.5)
      .at_least(0.0)
      .unit("m")
      .describe("a start inside an obstacle plans from the nearest free cell within this distance");
  p.add("goal_tolerance", &goal_tolerance_, 0.0)
      .at_least(0.0)
      .unit("m")
      .describe("distance that counts a goal as reached; 0: mission.goal_tolerance");
  p.add("min_turning_radius", &min_turning_radius_, 0.4)
      .at_least(0.01)
      .unit("m")
      .describe("hybrid_astar: the radius of the arcs (the robot's minimum turning radius, Nav2 Smac)");
  p.add("allow_reverse", &allow_reverse_, true)
      .describe("hybrid_astar: backwards moves too (Reeds-Shepp-like search; false: forwards only, Dubins-like)");
  p.add("heading_bins", &heading_bins_, 72).range(8, 1024).describe("hybrid_astar: heading bins of the search");
  p.add("reverse_penalty", &reverse_penalty_, 2.0)
      .at_least(1.0)
      .describe("hybrid_astar: multiplies the cost of a backwards move (Nav2 Smac reverse_penalty)");
  p.add("change_penalty", &change_penalty_, 1.0)
      .at_least(0.0)
      .unit("m")
      .describe("hybrid_astar: cost added where the direction of travel flips (a cusp)");
  p.add("non_straight_penalty", &non_straight_penalty_, 1.05)
      .at_least(1.0)
      .describe("hybrid_astar: multiplies the cost of an arc (Nav2 Smac non_straight_penalty)");
  p.add("search_xy_tolerance", &search_xy_tolerance_, 0.15)
      .at_least(0.0)
      .unit("m")
      .describe("hybrid_astar: a search pose this close to the goal ends the search (the path's last pose is the goal)");
  p.add("search_yaw_tolerance", &search_yaw_tolerance_, 0.15)
      .range(0.0, M_PI)
      .unit("rad")
      .describe("hybrid_astar: a search pose this close to a goal's heading ends the search");
  p.add("enforce_path_inversion", &enforce_path_inversion_, false)
      .describe(
          "publish the path only up to its next cusp (where the direction of travel flips), and the rest "
          "once the vehicle is within the inversion tolerances of that cusp (Nav2 enforce_path_inversion)");
  p.add("inversion_xy_tolerance", &inversion_xy_tolerance_, 0.2)
      .at_least(0.0)
      .unit("m")
      .describe("distance to a cusp that counts it as reached (enforce_path_inversion)");
  p.add("inversion_yaw_tolerance", &inversion_yaw_tolerance_, 0.4)
      .range(0.0, M_PI)
      .unit("rad")
      .describe("heading error at a cusp that counts it as reached (enforce_path_inversion)");
}

bool GlobalPlanner::on_validate(std::string* error) const {
  InflationParams ip;
  ip.inflation_radius = inflation_radius_;
  ip.cost_scaling_factor = cost_scaling_factor_;
  ip.inscribed_radius = inscribed_radius_;
  std::string why;
  if (!ip.validate(&why)) {
    *error = "global_planner: " + why;
    return false;
  }
  return true;
}

void GlobalPlanner::on_init(const InitContext& ctx) {
  map_ = ctx.map;
  if (!map_)
    throw PluginError("global_planner needs the pipeline's map (a `map` or `world` source with one layer); add one");
  mission_ = ctx.mission ? *ctx.mission : MissionSpec{};
  if (!ctx.mission) mission_.goals.clear();
  // In a pipeline the map sources fill the grid after this init (on_maps_ready());
  // a provider driven without one may hand a filled grid here.
  if (map_->cell_count() > 0) setup_from_map();
}

void GlobalPlanner::on_maps_ready(const InitContext& ctx) {
  if (ctx.map) map_ = ctx.map;
  setup_from_map();
}

void GlobalPlanner::setup_from_map() {
  const GridGeometry& gg = map_->geometry();
  if (gg.size[2] != 1 || gg.resolution[0] != gg.resolution[1])
    throw PluginError(
        fmt::format("global_planner plans on a one-layer map with square cells; the pipeline's map "
                    "has {} layers and resolution {} x {} m",
                    gg.size[2], gg.resolution[0], gg.resolution[1]));
  PlannerParams pp;
  parse_planner_algorithm(algorithm_, &pp.algorithm);
  parse_unknown_space(unknown_space_, &pp.unknown);
  pp.cost_penalty = cost_penalty_;
  pp.lethal_cost = lethal_cost_;
  pp.unknown_cost = unknown_cost_;
  pp.max_expansions = static_cast<std::size_t>(max_expansions_);
  std::string why;
  if (!pp.validate(&why)) throw PluginError("global_planner: " + why);
  planner_.set_params(pp);
  HybridParams hp;
  hp.min_turning_radius = min_turning_radius_;
  hp.allow_reverse = allow_reverse_;
  hp.heading_bins = heading_bins_;
  hp.reverse_penalty = reverse_penalty_;
  hp.change_penalty = change_penalty_;
  hp.non_straight_penalty = non_straight_penalty_;
  hp.cost_penalty = cost_penalty_;
  hp.lethal_cost = lethal_cost_;
  hp.unknown_blocks = unknown_space_ == "forbidden";
  hp.goal_xy_tolerance = search_xy_tolerance_;
  hp.goal_yaw_tolerance = search_yaw_tolerance_;
  hp.max_expansions = static_cast<std::size_t>(max_expansions_);
  hp.escape_radius = start_search_radius_;
  hybrid_.set_params(hp);

  CostmapGeometry g;
  g.nx = gg.size[0];
  g.ny = gg.size[1];
  g.resolution = gg.resolution[0];
  g.origin_x = gg.origin[0];
  g.origin_y = gg.origin[1];
  base_.reset(g, FREE_SPACE);
  mirror_.reset(*map_);
  std::uint8_t* d = base_.mutable_data();
  const std::vector<std::int8_t>& occ = mirror_.cells();
  for (std::size_t i = 0; i < occ.size(); ++i)
    d[i] = occupancy_to_cost(static_cast<Cell>(occ[i]), UnknownPolicy::kUnknown);
  InflationParams ip;
  ip.inflation_radius = inflation_radius_;
  ip.cost_scaling_factor = cost_scaling_factor_;
  ip.inscribed_radius = inscribed_radius_;
  inflation_.set_params(ip);
  inflation_.inflate(base_, &inflated_);

  tolerance_ = goal_tolerance_ > 0.0 ? goal_tolerance_ : mission_.goal_tolerance;
  yaw_tolerance_ = mission_.yaw_tolerance;
  goals_.reserve(std::max<std::size_t>(mission_.goals.size(), 1));
  raw_.reserve(base_.cell_count() + 2);
  path_.reserve(static_cast<std::size_t>(path_capacity_));
  direction_.reserve(static_cast<std::size_t>(path_capacity_));
  segment_end_.reserve(static_cast<std::size_t>(path_capacity_));
  why_.reserve(1024);
  status_.reserve(1024);
  ref_.speed_limit = mission_.max_speed;
  reset();
  // Size the planner's buffers now (a plan from the start to the first goal).
  if (!goals_.empty()) {
    const Pose s = mission_.start_pose();
    if (algorithm_ == "hybrid_astar")
      hybrid_.plan(inflated_, s.position[0], s.position[1], s.yaw(), goals_[0].pose.position[0],
                   goals_[0].pose.position[1], goals_[0].pose.yaw(), goals_[0].has_yaw, &hybrid_path_, &why_);
    else
      planner_.plan(inflated_, s.position[0], s.position[1], goals_[0].pose.position[0], goals_[0].pose.position[1],
                    &raw_, &why_);
  }
}

void GlobalPlanner::reset() {
  goals_.clear();
  for (const MissionGoal& mg : mission_.goals) goals_.push_back({mg.pose(), mg.has_yaw});
  goal_ = 0;
  complete_ = failed_ = have_path_ = false;
  need_plan_ = true;
  best_distance_ = std::numeric_limits<double>::infinity();
  best_time_ = last_plan_time_ = 0.0;
  path_.clear();
  direction_.clear();
  segment_end_.clear();
  segment_ = 0;
  ref_.path = nullptr;
  ref_.path_size = 0;
  ++ref_.path_version;
  if (goals_.empty()) {
    hold(mission_.start_position[0], mission_.start_position[1], mission_.start_yaw);
    status_ = "global_planner: no goal (waiting for one)";
    need_plan_ = false;
  } else {
    publish_goal();
    status_ = "planning";
  }
}

bool GlobalPlanner::set_goal(const Pose& goal, std::string* why) {
  if (!map_) {
    if (why) *why = "global_planner is not initialised";
    return false;
  }
  if (!std::isfinite(goal.position[0]) || !std::isfinite(goal.position[1])) {
    if (why) *why = "global_planner: the goal's position is not finite";
    return false;
  }
  goals_.clear();
  goals_.push_back({goal, true});
  goal_ = 0;
  complete_ = failed_ = false;
  need_plan_ = true;
  best_distance_ = std::numeric_limits<double>::infinity();
  publish_goal();
  return true;
}

void GlobalPlanner::publish_goal() {
  const Goal& g = goals_[static_cast<std::size_t>(goal_)];
  ref_.goal = g.pose;
  ref_.goal_orientation = g.has_yaw;
  ref_.goal_index = goal_;
  ref_.goal_count = static_cast<int>(goals_.size());
}

void GlobalPlanner::hold(double x, double y, double yaw) {
  path_.clear();
  path_.push_back(Pose::from_yaw({x, y, 0.0}, yaw));
  direction_.assign(1, 1);
  segment_end_.assign(1, 0);
  segment_ = 0;
  ref_.goal = path_[0];
  ref_.goal_orientation = true;
  ref_.path = path_.data();
  ref_.path_size = 1;
  ++ref_.path_version;
  have_path_ = false;
}

void GlobalPlanner::refresh_map() {
  std::uint8_t* d = base_.mutable_data();
  const std::vector<std::int8_t>& occ = mirror_.cells();
  const std::vector<Window>& changed = mirror_.sync(
      *map_, [&](std::size_t i) { d[i] = occupancy_to_cost(static_cast<Cell>(occ[i]), UnknownPolicy::kUnknown); });
  if (changed.empty()) return;
  inflation_.update(base_, changed, &inflated_);
  if (replan_on_map_change_ && !complete_) need_plan_ = true;
}

bool GlobalPlanner::find_start(int* ix, int* iy) const {
  const bool unknown_blocks = unknown_space_ == "forbidden";
  const auto blocked = [&](int x, int y) {
    const int v = inflated_.at(x, y);
    if (v == NO_INFORMATION) return unknown_blocks;
    return v >= lethal_cost_;
  };
  if (!blocked(*ix, *iy)) return true;
  const int R = static_cast<int>(std::ceil(start_search_radius_ / inflated_.resolution()));
  int best = -1, bx = 0, by = 0;
  for (int dy = -R; dy <= R; ++dy)
    for (int dx = -R; dx <= R; ++dx) {
      const int d2 = dx * dx + dy * dy;
      if (d2 > R * R || !inflated_.contains(*ix + dx, *iy + dy) || blocked(*ix + dx, *iy + dy)) continue;
      if (best < 0 || d2 < best) {
        best = d2;
        bx = *ix + dx;
        by = *iy + dy;
      }
    }
  if (best < 0) return false;
  *ix = bx;
  *iy = by;
  return true;
}

void GlobalPlanner::set_status_following() {
  status_.clear();
  status_ += "following the path to goal ";
  status_ += std::to_string(goal_ + 1);
  status_ += " of ";
  status_ += std::to_string(goals_.size());
}

bool GlobalPlanner::plan_from(double x, double y, double yaw) {
  const Goal& g = goals_[static_cast<std::size_t>(goal_)];
  const double gx = g.pose.position[0], gy = g.pose.position[1];
  double sx = x, sy = y;
  bool moved = false;
  int six, siy;
  if (inflated_.world_to_map(x, y, &six, &siy)) {
    const int ox = six, oy = siy;
    if (find_start(&six, &siy) && (six != ox || siy != oy)) {
      inflated_.map_to_world(six, siy, &sx, &sy);
      moved = true;
    }
  }
  why_.clear();
  const bool hybrid = algorithm_ == "hybrid_astar";
  const bool ok = hybrid ? plan_hybrid(x, y, yaw, g) : planner_.plan(inflated_, sx, sy, gx, gy, &raw_, &why_);
  ++plans_;
  if (ok) {
    if (!hybrid) {
      path_.clear();
      const std::size_t cap = static_cast<std::size_t>(path_capacity_) - (moved ? 1 : 0);
      if (moved) path_.push_back(Pose::from_yaw({x, y, 0.0}, std::atan2(sy - y, sx - x)));
      const std::size_t n = raw_.size();
      const std::size_t m = std::min(n, cap);
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i =
            m == n ? k
                   : (m > 1 ? static_cast<std::size_t>(std::llround(static_cast<double>(k) * (n - 1) / (m - 1)))
                            : n - 1);
        path_.push_back(Pose::from_yaw({raw_[i].x, raw_[i].y, 0.0}, raw_[i].yaw));
      }
      if (g.has_yaw && !path_.empty()) path_.back() = g.pose;
      direction_.assign(path_.size(), 1);
    }
    // Segments: split at every cusp (a pose whose next move runs the other way).
    segment_end_.clear();
    for (std::size_t i = 1; i + 1 < path_.size(); ++i)
      if (direction_[i + 1] != direction_[i]) segment_end_.push_back(static_cast<int>(i));
    segment_end_.push_back(static_cast<int>(path_.size()) - 1);
    publish_goal();
    have_path_ = true;
    publish_segment(0);
    set_status_following();
    return true;
  }
  const bool budget =
      (hybrid ? hybrid_.last_expansions() : planner_.last_expansions()) >= static_cast<std::size_t>(max_expansions_);
  if (budget) {
    // Not an answer yet: keep the previous path, or hold the pose until a plan succeeds.
    if (!have_path_) hold(x, y, yaw);
    status_ = "global_planner: " + why_;
    return false;
  }
  failed_ = true;
  complete_ = true;
  status_ = fmt::format(
      "global_planner: goal {} of {} at ({:.2f}, {:.2f}) cannot be reached from ({:.2f}, {:.2f}): "
      "{}; holding the current pose",
      goal_ + 1, goals_.size(), gx, gy, x, y, why_);
  hold(x, y, yaw);
  if (logger()) logger()->error(status_);
  return false;
}

bool GlobalPlanner::plan_hybrid(double x, double y, double yaw, const Goal& g) {
  if (!hybrid_.plan(inflated_, x, y, yaw, g.pose.position[0], g.pose.position[1], g.pose.yaw(), g.has_yaw,
                    &hybrid_path_, &why_))
    return false;
  path_.clear();
  direction_.clear();
  const std::size_t n = hybrid_path_.size();
  const std::size_t m = std::min(n, static_cast<std::size_t>(path_capacity_));
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i =
        m == n ? k : (m > 1 ? static_cast<std::size_t>(std::llround(static_cast<double>(k) * (n - 1) / (m - 1))) : n - 1);
    const HybridPose& q = hybrid_path_[i];
    path_.push_back(Pose::from_yaw({q.x, q.y, 0.0}, q.yaw));
    direction_.push_back(q.direction);
  }
  if (g.has_yaw) path_.back() = g.pose;
  return true;
}

void GlobalPlanner::publish_segment(int s) {
  segment_ = enforce_path_inversion_ ? s : static_cast<int>(segment_end_.size()) - 1;
  const int begin = enforce_path_inversion_ && segment_ > 0 ? segment_end_[static_cast<std::size_t>(segment_ - 1)] : 0;
  const int end = segment_end_[static_cast<std::size_t>(segment_)];
  ref_.path = path_.data() + begin;
  ref_.path_size = end - begin + 1;
  ++ref_.path_version;
  // A path with cusps measures progress towards its next cusp: that distance starts afresh.
  if (segment_end_.size() > 1) best_distance_ = std::numeric_limits<double>::infinity();
}

const Reference& GlobalPlanner::update(const ReferenceInput& in) {
  const double x = in.pose.position[0], y = in.pose.position[1], yaw = in.pose.yaw();
  ref_.extension[kVehicleX] = static_cast<float>(x);
  ref_.extension[kVehicleY] = static_cast<float>(y);
  ref_.extension[kVehicleYaw] = static_cast<float>(yaw);
  if (complete_ || goals_.empty()) return ref_;
  refresh_map();

  const Goal* g = &goals_[static_cast<std::size_t>(goal_)];
  double d = std::hypot(x - g->pose.position[0], y - g->pose.position[1]);
  if (d < tolerance_ && (!g->has_yaw || std::abs(wrap(yaw - g->pose.yaw())) < yaw_tolerance_)) {
    if (goal_ + 1 >= static_cast<int>(goals_.size())) {
      complete_ = true;
      status_ = "mission complete";
      return ref_;
    }
    ++goal_;
    publish_goal();
    need_plan_ = true;
    best_distance_ = std::numeric_limits<double>::infinity();
    g = &goals_[static_cast<std::size_t>(goal_)];
    d = std::hypot(x - g->pose.position[0], y - g->pose.position[1]);
  }
  if (have_path_ && segment_ + 1 < static_cast<int>(segment_end_.size())) {
    // enforce_path_inversion: the next segment once the cusp is reached.
    const Pose& c = path_[static_cast<std::size_t>(segment_end_[static_cast<std::size_t>(segment_)])];
    if (std::hypot(x - c.position[0], y - c.position[1]) < inversion_xy_tolerance_ &&
        std::abs(wrap(yaw - c.yaw())) < inversion_yaw_tolerance_) {
      publish_segment(segment_ + 1);
      best_time_ = in.time;
    }
  }
  if (have_path_ && segment_ + 1 < static_cast<int>(segment_end_.size())) {
    // Progress counts towards the cusp ahead.
    const Pose& c = path_[static_cast<std::size_t>(segment_end_[static_cast<std::size_t>(segment_)])];
    d = std::hypot(x - c.position[0], y - c.position[1]);
  }
  if (d < best_distance_ - stall_distance_ || !std::isfinite(best_distance_)) {
    best_distance_ = d;
    best_time_ = in.time;
  } else if (stall_time_ > 0.0 && in.time - best_time_ > stall_time_) {
    need_plan_ = true;
    best_distance_ = d;
    best_time_ = in.time;
  }
  if (replan_period_ > 0.0 && in.time - last_plan_time_ >= replan_period_) need_plan_ = true;
  if (need_plan_) {
    need_plan_ = false;
    last_plan_time_ = in.time;
    plan_from(x, y, yaw);
  }
  // The path pose nearest to the vehicle.
  int best = 0;
  double bd = std::numeric_limits<double>::infinity();
  for (int i = 0; i < ref_.path_size; ++i) {
    const double dx = ref_.path[i].position[0] - x;
    const double dy = ref_.path[i].position[1] - y;
    const double e = dx * dx + dy * dy;
    if (e < bd) {
      bd = e;
      best = i;
    }
  }
  ref_.extension[kPathIndex] = static_cast<float>(best);
  return ref_;
}

}  // namespace mppi::plugins
