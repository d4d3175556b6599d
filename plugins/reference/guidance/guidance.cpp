// `guidance` reference provider (guidance.hpp).
#include "guidance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mppi::plugins {

using guidance::UnknownSpace;
using gridsearch::Status;
using clock_type = std::chrono::steady_clock;

namespace {

constexpr int kExtRecovery = GoalSequence::kExtensionCount;  // active recovery + 1, 0: none
constexpr int kExtPlanning = GoalSequence::kExtensionCount + 1;
/// Below this horizontal distance to the carrot the bearing is ill-defined: the yaw is held.
constexpr double kYawHoldDistance = 1.0;

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

double dist(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

const char* Guidance::recovery_name(Recovery r) {
  switch (r) {
    case Recovery::kReplan: return "replan";
    case Recovery::kClimb: return "climb";
    case Recovery::kBackOff: return "back_off";
    case Recovery::kReplanUnknownFree: return "replan_unknown_free";
    case Recovery::kCount: break;
  }
  return "?";
}

std::vector<std::string> Guidance::extension_names() const {
  std::vector<std::string> n = GoalSequence::extension_names();
  n.emplace_back("guidance_recovery");
  n.emplace_back("guidance_planning");
  return n;
}

void Guidance::on_declare_parameters(ParameterDeclarer& p) {
  const GoalSequenceOptions d;
  p.add("yaw_mode", &yaw_mode_, std::string("next_goal")).choices({"next_goal", "fixed", "goal"})
      .describe("desired heading: bearing to the carrot, mission.start_yaw, or the goal's own yaw");
  p.add("land", &opt_.land, d.land).describe("after the last goal, descend to landing_height and land");
  p.add("landing_height", &opt_.landing_height, d.landing_height).unit("m").describe("ground level for landing");
  p.add("landed_tolerance", &opt_.landed_tolerance, d.landed_tolerance).positive().unit("m")
      .describe("|z - landing_height| below this counts as landed");
  p.add("landed_speed", &opt_.landed_speed, d.landed_speed).positive().unit("m/s")
      .describe("and speed below this counts as landed");
  p.add("algorithm", &algorithm_, std::string("astar")).choices({"astar", "theta_star"})
      .describe("A* on the 26-connected voxel grid (path shortened by line of sight), or Theta* (any-angle, slower)");
  p.add("unknown_space", &unknown_space_, std::string("costly")).choices({"free", "costly", "forbidden"})
      .describe("how the path treats unknown cells: as free, at unknown_cost, or not at all");
  p.add("unknown_cost", &unknown_cost_, 0.5).at_least(0.0)
      .describe("extra cost of an unknown cell (unknown_space: costly), in units of the proximity cost");
  p.add("cost_penalty", &cost_penalty_, 5.0).at_least(0.0)
      .describe("weight of the cells' costs in a move's cost (0: shortest path)");
  p.add("clearance", &clearance_, 0.5).at_least(0.0).unit("m")
      .describe("cells whose centre is nearer than this to an occupied cell's centre are closed to the path");
  p.add("inflation_radius", &inflation_radius_, 2.0).at_least(0.0).unit("m")
      .describe("cells nearer than this to an occupied cell cost more (quadratic in the distance); >= clearance");
  p.add("z_min", &z_min_, 0.5).unit("m").describe("lowest altitude of the path (maps of several layers)");
  p.add("z_max", &z_max_, -1.0).unit("m")
      .describe("highest altitude of the path; -1: the map's top less the clearance");
  p.add("snap_radius", &snap_radius_, 1.5).at_least(0.0).unit("m")
      .describe("a start or goal in a closed cell plans from the nearest open cell this close");
  p.add("max_expansions", &max_expansions_, 300000).range(1, 1 << 30)
      .describe("most nodes one plan expands (its budget); a plan that runs out keeps the previous path");
  p.add("expansions_per_cycle", &expansions_per_cycle_, 5000).range(1, 1 << 30)
      .describe("most nodes expanded in one control cycle: a plan is spread over cycles and never holds the loop");
  p.add("field_cells_per_cycle", &field_cells_per_cycle_, 400000).range(1, 1 << 30)
      .describe("most cell updates of the planning field's build in one control cycle (the field is built in "
                "slices before each search)");
  p.add("lookahead", &lookahead_, 4.0).positive().unit("m")
      .describe("the carrot's distance along the path beyond the vehicle");
  p.add("replan_period", &replan_period_, 1.0).at_least(0.0).unit("s")
      .describe("after a map change, replan at most this often (at once when the path crosses a newly occupied cell)");
  p.add("stuck_time", &stuck_time_, 6.0).positive().unit("s")
      .describe("no progress along the path for this long starts the next recovery");
  p.add("progress_distance", &progress_distance_, 0.5).positive().unit("m")
      .describe("decrease of the path length left to the goal that counts as progress");
  p.add("recoveries", &recoveries_, std::vector<std::string>{"replan", "climb", "back_off", "replan_unknown_free"})
      .choices({"replan", "climb", "back_off", "replan_unknown_free"})
      .describe("recoveries tried in order when stuck; after the last one fails the mission is given up");
  p.add("recovery_time", &recovery_time_, 3.0).positive().unit("s").describe("how long climb and back_off hold their carrot");
  p.add("climb_height", &climb_height_, 1.5).positive().unit("m").describe("climb: carrot this far above the vehicle");
  p.add("back_off_distance", &back_off_distance_, 2.0).positive().unit("m")
      .describe("back_off: carrot this far back from the vehicle, away from the path's carrot");
  p.add("min_speed", &min_speed_, 0.5).positive().unit("m/s")
      .describe("speed governor: the lowest speed limit it sets (at an obstacle, or with no known-free path ahead)");
  p.add("slow_distance", &slow_distance_, 0.0).at_least(0.0).unit("m")
      .describe("speed governor: nearer than this to an occupied cell the speed limit falls linearly to min_speed "
                "(0: off)");
  p.add("brake_deceleration", &brake_deceleration_, 1.0).at_least(0.0).unit("m/s^2")
      .describe("speed governor: speed limit sqrt(2 a s), s the known-free length of the path ahead, so that the "
                "vehicle can stop before space it has not seen (0: off)");
  p.add("path_capacity", &path_capacity_, 512).range(2, 1 << 20)
      .describe("most poses of Reference::path (a longer path is thinned evenly); at most "
                "controller.reference_path_capacity for the CUDA backend");
}

guidance::VoxelPlannerParams Guidance::planner_params(UnknownSpace unknown) const {
  guidance::VoxelPlannerParams pp;
  pp.mode = algorithm_ == "astar" ? gridsearch::Mode::kAStar : gridsearch::Mode::kThetaStar;
  pp.unknown = unknown;
  pp.unknown_cost = unknown_cost_;
  pp.cost_penalty = cost_penalty_;
  pp.clearance = clearance_;
  pp.inflation_radius = inflation_radius_;
  pp.z_min = z_min_;
  pp.z_max = z_max_ >= 0.0 ? z_max_ : std::numeric_limits<double>::infinity();
  if (map_ && z_max_ < 0.0) {
    const GridGeometry& g = map_->geometry();
    pp.z_max = g.origin[2] + g.size[2] * g.resolution[2] - clearance_;
  }
  pp.max_expansions = static_cast<std::size_t>(max_expansions_);
  pp.snap_radius = snap_radius_;
  return pp;
}

bool Guidance::on_validate(std::string* error) const {
  guidance::VoxelPlannerParams pp;
  pp.clearance = clearance_;
  pp.inflation_radius = inflation_radius_;
  if (inflation_radius_ < clearance_) {
    *error = fmt::format("guidance: inflation_radius {} m is below clearance {} m; raise inflation_radius to at least {}",
                         inflation_radius_, clearance_, clearance_);
    return false;
  }
  if (z_max_ >= 0.0 && !(z_min_ < z_max_)) {
    *error = fmt::format("guidance: the altitude band [z_min {}, z_max {}] m is empty; set z_min below z_max", z_min_,
                         z_max_);
    return false;
  }
  UnknownSpace u;
  if (!guidance::parse_unknown_space(unknown_space_, &u)) {
    *error = "guidance: unknown_space '" + unknown_space_ + "' is not one of free, costly, forbidden";
    return false;
  }
  return true;
}

void Guidance::on_init(const InitContext& ctx) {
  if (!ctx.mission) throw PluginError("guidance needs a mission: section (start, goals) in the YAML");
  map_ = ctx.map;
  if (!map_)
    throw PluginError("guidance plans on the controller's map: add a `map:` (or `world:`) source to the pipeline");
  opt_.yaw_mode = yaw_mode_ == "fixed" ? YawMode::kFixed : yaw_mode_ == "goal" ? YawMode::kGoal : YawMode::kNextGoal;
  opt_.reference_integral = 0.0;
  mission_ = *ctx.mission;
  sequence_.clear();
  for (const std::string& r : recoveries_) {
    for (int k = 0; k < static_cast<int>(Recovery::kCount); ++k)
      if (r == recovery_name(static_cast<Recovery>(k))) sequence_.push_back(static_cast<Recovery>(k));
  }
  seq_ = std::make_unique<GoalSequence>(mission_, opt_);
  ref_ = seq_->reference();
  if (map_->cell_count() > 0) setup();
}

void Guidance::on_maps_ready(const InitContext& ctx) {
  if (ctx.map) map_ = ctx.map;
  setup();
}

void Guidance::setup() {
  const guidance::VoxelPlannerParams pp = planner_params(guidance::UnknownSpace::kFree);
  std::string why;
  if (!pp.validate(&why)) throw PluginError("guidance: " + why);
  planner_.set_params(pp);
  planner_.prepare(*map_);  // sizes the field and the search's buffers for this map
  const std::size_t cap = std::max<std::size_t>(4096, static_cast<std::size_t>(map_->nx() + map_->ny() + map_->nz()) * 4);
  path_.reserve(cap);
  next_.reserve(cap);
  arc_.reserve(cap);
  poses_.reserve(static_cast<std::size_t>(path_capacity_));
  why_.reserve(512);
  failure_.reserve(512);
  reset();
}

void Guidance::reset() {
  if (seq_) seq_ = std::make_unique<GoalSequence>(mission_, opt_);
  UnknownSpace u = UnknownSpace::kCostly;
  guidance::parse_unknown_space(unknown_space_, &u);
  unknown_ = u;
  if (seq_) ref_ = seq_->reference();
  goal_index_ = -1;
  landing_ = false;
  planning_ = want_plan_ = have_path_ = false;
  planned_version_ = 0;
  last_plan_time_ = -1e9;
  path_.clear();
  arc_.clear();
  poses_.clear();
  seg_ = 0;
  s_vehicle_ = remaining_ = 0.0;
  best_remaining_ = std::numeric_limits<double>::infinity();
  last_progress_time_ = longest_no_progress_ = no_progress_time_ = 0.0;
  next_recovery_ = 0;
  active_ = -1;
  stuck_events_ = 0;
  std::fill(std::begin(rec_count_), std::end(rec_count_), 0);
  failure_.clear();
  failed_ = false;
  plans_ = plans_found_ = budget_exhausted_ = plan_cycles_ = plan_cycles_max_ = 0;
  plan_ms_ = plan_ms_max_ = plan_ms_sum_ = cycle_ms_max_ = 0.0;
  expansions_max_ = 0;
  governed_time_ = speed_limit_sum_ = 0.0;
  speed_limit_min_ = std::numeric_limits<double>::infinity();
  governed_cycles_ = 0;
  gov_last_time_ = 0.0;
  stall_since_ = 0.0;
  last_time_ = 0.0;
}

bool Guidance::set_goal(const Pose& goal, std::string* why) {
  if (!seq_) {
    if (why) *why = "guidance is not initialised";
    return false;
  }
  seq_->set_goal(goal);
  failed_ = false;
  goal_index_ = -1;  // a new goal: plan for it
  return true;
}

bool Guidance::mission_failed(std::string* why) const {
  if (!failed_) return false;
  if (why) *why = "guidance: " + failure_;
  return true;
}

void Guidance::give_up(const std::string& why) {
  failed_ = true;
  failure_ = why;
  planning_ = want_plan_ = false;
  if (logger()) logger()->error("guidance: " + why);
}

void Guidance::request_plan(UnknownSpace unknown) {
  unknown_ = unknown;
  want_plan_ = true;
  planning_ = false;  // a search in progress is superseded
}

void Guidance::start_plan(double now) {
  const auto t0 = clock_type::now();
  want_plan_ = false;
  planner_.set_params(planner_params(unknown_));
  planner_.prepare_begin(*map_);
  planned_version_ = map_->version();
  last_plan_time_ = now;
  searching_ = false;
  planning_ = true;
  plan_cycles_ = 0;
  ++plans_;
  plan_ms_ = ms_since(t0);
}

void Guidance::continue_plan(const std::array<double, 3>& from, double now) {
  const auto t0 = clock_type::now();
  ++plan_cycles_;
  if (!searching_) {
    // The field first (in slices), then the search from where the vehicle is now.
    const bool ready = planner_.prepare_step(static_cast<std::size_t>(field_cells_per_cycle_));
    if (!ready) {
      plan_ms_ += ms_since(t0);
      return;
    }
    bool unreachable = false;
    why_.clear();
    if (!planner_.begin(from, seq_goal_, &why_, &unreachable)) {
      planning_ = false;
      plan_ms_ += ms_since(t0);
      if (unreachable)
        give_up(fmt::format("goal {} of {} cannot be reached: {}", goal_index_ + 1, std::max(1, seq_->goal_count()), why_));
      return;  // a start that cannot be planned from: the previous path stays, tried again later
    }
    searching_ = true;
  }
  const Status st = planner_.step(static_cast<std::size_t>(expansions_per_cycle_));
  plan_ms_ += ms_since(t0);
  if (st == Status::kRunning) return;
  planning_ = false;
  last_plan_time_ = now;
  plan_ms_max_ = std::max(plan_ms_max_, plan_ms_);
  plan_ms_sum_ += plan_ms_;
  plan_cycles_max_ = std::max(plan_cycles_max_, plan_cycles_);
  expansions_max_ = std::max(expansions_max_, planner_.expansions());
  if (st == Status::kFound) {
    ++plans_found_;
    planner_.path(&next_);
    path_.swap(next_);
    arc_.clear();
    arc_.push_back(0.0);
    for (std::size_t i = 1; i < path_.size(); ++i) arc_.push_back(arc_.back() + dist(path_[i - 1], path_[i]));
    poses_.clear();
    const std::size_t n = path_.size(), cap = static_cast<std::size_t>(path_capacity_);
    const std::size_t m = std::min(n, cap);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i =
          m == n ? k : static_cast<std::size_t>(std::llround(static_cast<double>(k) * (n - 1) / (m - 1)));
      const std::size_t j = std::min(i + 1, n - 1);
      const double yaw = j != i ? std::atan2(path_[j][1] - path_[i][1], path_[j][0] - path_[i][0]) : 0.0;
      poses_.push_back(Pose::from_yaw(path_[i], yaw));
    }
    ++path_version_;
    seg_ = 0;
    have_path_ = true;
    reset_best_ = true;  // progress is measured on the new path from here
    return;
  }
  if (st == Status::kBudget) {
    ++budget_exhausted_;
    return;  // the previous path stays; the next trigger tries again
  }
  // Every cell the search may enter was expanded.
  if (unknown_ == UnknownSpace::kForbidden) {
    request_plan(UnknownSpace::kFree);  // unknown space may hold the way
    return;
  }
  give_up(fmt::format("goal {} of {} at ({:.2f}, {:.2f}, {:.2f}) cannot be reached from ({:.2f}, {:.2f}, {:.2f}): every "
                      "route through the map is closed ({} cells searched, unknown space {})",
                      goal_index_ + 1, std::max(1, seq_->goal_count()), seq_goal_[0], seq_goal_[1], seq_goal_[2],
                      planner_.start_point()[0], planner_.start_point()[1], planner_.start_point()[2],
                      planner_.expansions(), guidance::unknown_space_name(unknown_)));
}

bool Guidance::path_blocked_on_map() const {
  // The path from the vehicle's segment on, sampled at a quarter of the finest cell edge.
  const GridGeometry& g = map_->geometry();
  const double h = 0.25 * std::min({g.resolution[0], g.resolution[1], g.resolution[2]});
  for (std::size_t i = seg_; i + 1 < path_.size(); ++i) {
    const auto& a = path_[i];
    const auto& b = path_[i + 1];
    const int n = std::max(1, static_cast<int>(std::ceil(dist(a, b) / h)));
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      if (map_->at_point(static_cast<float>(a[0] + t * (b[0] - a[0])), static_cast<float>(a[1] + t * (b[1] - a[1])),
                         static_cast<float>(a[2] + t * (b[2] - a[2]))) == Cell::kOccupied)
        return true;
    }
  }
  return false;
}

double Guidance::obstacle_distance(const std::array<double, 3>& p, double reach) const {
  // The nearest occupied cell (its box) within `reach` of p; reach when none.
  const GridGeometry& g = map_->geometry();
  int lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::max(0, static_cast<int>(std::floor((p[i] - reach - g.origin[i]) / g.resolution[i])));
    hi[i] = std::min(g.size[i] - 1, static_cast<int>(std::floor((p[i] + reach - g.origin[i]) / g.resolution[i])));
    if (lo[i] > hi[i]) return reach;
  }
  double best = reach * reach;
  for (int iz = lo[2]; iz <= hi[2]; ++iz)
    for (int iy = lo[1]; iy <= hi[1]; ++iy)
      for (int ix = lo[0]; ix <= hi[0]; ++ix) {
        if (map_->at(ix, iy, iz) != Cell::kOccupied) continue;
        const int id[3] = {ix, iy, iz};
        double d2 = 0.0;
        for (int i = 0; i < 3; ++i) {
          const double c0 = g.origin[i] + id[i] * g.resolution[i];
          const double q = std::clamp(p[i], c0, c0 + g.resolution[i]);
          d2 += (q - p[i]) * (q - p[i]);
        }
        best = std::min(best, d2);
      }
  return std::sqrt(best);
}

double Guidance::known_free_ahead(const std::array<double, 3>& p, double reach) const {
  // From p to its projection on the path, then along the path: the length up to
  // the first cell that is not known free (reach when all of it is).
  const GridGeometry& g = map_->geometry();
  const double h = 0.25 * std::min({g.resolution[0], g.resolution[1], g.resolution[2]});
  double walked = 0.0;
  auto free_at = [&](const std::array<double, 3>& q) {
    return map_->at_point(static_cast<float>(q[0]), static_cast<float>(q[1]), static_cast<float>(q[2])) ==
           Cell::kFree;
  };
  auto walk = [&](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    const double L = dist(a, b);
    const int n = std::max(1, static_cast<int>(std::ceil(L / h)));
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      if (!free_at({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])})) {
        walked += (t - 0.5 / n) * L;
        return false;
      }
      if (walked + t * L >= reach) {
        walked = reach;
        return false;
      }
    }
    walked += L;
    return true;
  };
  if (!free_at(p)) return 0.0;
  std::array<double, 3> from = p;
  if (!have_path_ || path_.size() < 2) {
    walk(from, seq_goal_);
    return std::min(walked, reach);
  }
  // The vehicle's projection on its segment (project() set seg_ and s_vehicle_).
  const double L = arc_[seg_ + 1] - arc_[seg_];
  const double t = L > 0.0 ? std::clamp((s_vehicle_ - arc_[seg_]) / L, 0.0, 1.0) : 0.0;
  std::array<double, 3> q{};
  for (int i = 0; i < 3; ++i) q[i] = path_[seg_][i] + t * (path_[seg_ + 1][i] - path_[seg_][i]);
  if (!walk(from, q)) return std::min(walked, reach);
  from = q;
  for (std::size_t i = seg_ + 1; i < path_.size(); ++i) {
    if (!walk(from, path_[i])) return std::min(walked, reach);
    from = path_[i];
  }
  return reach;  // known free up to the goal
}

double Guidance::governed_speed(const std::array<double, 3>& p, double v_max) {
  double v = v_max;
  if (slow_distance_ > 0.0) {
    const double d = obstacle_distance(p, slow_distance_);
    v = std::min(v, min_speed_ + (v_max - min_speed_) * std::clamp(d / slow_distance_, 0.0, 1.0));
  }
  if (brake_deceleration_ > 0.0) {
    // Far enough to stop from v_max, plus a metre.
    const double reach = v_max * v_max / (2.0 * brake_deceleration_) + 1.0;
    const double s = known_free_ahead(p, reach);
    v = std::min(v, std::max(min_speed_, std::sqrt(2.0 * brake_deceleration_ * std::max(0.0, s - 0.5))));
  }
  return std::max(std::min(v, v_max), std::min(min_speed_, v_max));
}

void Guidance::project(const std::array<double, 3>& p) {
  if (!have_path_ || path_.size() < 2) {
    remaining_ = dist(p, seq_goal_);
    return;
  }
  double best = std::numeric_limits<double>::infinity();
  std::size_t bi = seg_;
  double bt = 0.0;
  for (std::size_t i = seg_ > 0 ? seg_ - 1 : 0; i + 1 < path_.size(); ++i) {
    const auto& a = path_[i];
    const auto& b = path_[i + 1];
    const double L2 = (b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]);
    double t = 0.0;
    if (L2 > 0.0)
      t = std::clamp(((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1]) + (p[2] - a[2]) * (b[2] - a[2])) / L2,
                     0.0, 1.0);
    const std::array<double, 3> q{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
    const double d = dist(p, q);
    if (d < best) {
      best = d;
      bi = i;
      bt = t;
    }
  }
  seg_ = bi;
  s_vehicle_ = arc_[bi] + bt * (arc_[bi + 1] - arc_[bi]);
  remaining_ = arc_.back() - s_vehicle_ + best;
}

void Guidance::compose(const Reference& sr, const std::array<double, 3>& p) {
  const std::array<float, kReferenceExtensionSize> ext = ref_.extension;
  ref_ = sr;
  for (int i = GoalSequence::kExtensionCount; i < kReferenceExtensionSize; ++i)
    ref_.extension[static_cast<std::size_t>(i)] = ext[static_cast<std::size_t>(i)];
  std::array<double, 3> target = sr.goal.position;
  if (failed_) {
    target = hold_;
  } else if (active_ >= 0) {
    target = recovery_target_;
  } else if (have_path_ && path_.size() >= 2 && arc_.back() - s_vehicle_ > lookahead_) {
    const double s = s_vehicle_ + lookahead_;
    std::size_t j = seg_;
    while (j + 2 < arc_.size() && arc_[j + 1] < s) ++j;
    const double L = arc_[j + 1] - arc_[j];
    const double t = L > 0.0 ? std::clamp((s - arc_[j]) / L, 0.0, 1.0) : 1.0;
    for (int i = 0; i < 3; ++i) target[i] = path_[j][i] + t * (path_[j + 1][i] - path_[j][i]);
  }
  ref_.goal.position = target;
  if (opt_.yaw_mode == YawMode::kNextGoal) {
    const double dx = target[0] - p[0], dy = target[1] - p[1];
    if (std::hypot(dx, dy) >= kYawHoldDistance) yaw_ = std::atan2(dy, dx);
    ref_.goal.orientation = Pose::from_yaw(target, yaw_).orientation;
  }
  ref_.path = poses_.empty() ? nullptr : poses_.data();
  ref_.path_size = static_cast<int>(poses_.size());
  ref_.path_version = path_version_;
  ref_.extension[kExtRecovery] = static_cast<float>(active_ + 1);
  ref_.extension[kExtPlanning] = planning_ ? 1.f : 0.f;
}

const Reference& Guidance::update(const ReferenceInput& in) {
  if (!seq_) return ref_;
  const std::array<double, 3> p = in.pose.position;
  const double now = in.time;
  last_time_ = now;
  const Reference& sr = seq_->update(in.pose, in.has_velocity ? in.velocity.data() : nullptr);
  if (failed_ || seq_->complete() || seq_->landing()) {
    // Given up (holding the pose it had then), done, or on the landing leg: no path to follow.
    if (!failed_) {
      ref_ = sr;
      ref_.path = nullptr;
      ref_.path_size = 0;
      ref_.path_version = path_version_;
    }
    return ref_;
  }
  if (sr.goal_index != goal_index_) {
    // A new goal: plan for it, with the configured unknown-space policy and a fresh recovery list.
    goal_index_ = sr.goal_index;
    seq_goal_ = sr.goal.position;
    UnknownSpace u = UnknownSpace::kCostly;
    guidance::parse_unknown_space(unknown_space_, &u);
    have_path_ = false;
    path_.clear();
    arc_.clear();
    poses_.clear();
    ++path_version_;
    request_plan(u);
    best_remaining_ = std::numeric_limits<double>::infinity();
    last_progress_time_ = stall_since_ = now;
    next_recovery_ = 0;
    active_ = -1;
  }
  const auto t0 = clock_type::now();
  // Map changes: at once when the path now crosses an occupied cell, else at most every replan_period.
  if (!want_plan_ && !planning_ && have_path_ && map_->version() != planned_version_) {
    if (now - last_plan_time_ >= replan_period_ || path_blocked_on_map()) request_plan(unknown_);
  }
  if (want_plan_ && !planning_) start_plan(now);
  if (planning_) continue_plan(p, now);
  cycle_ms_max_ = std::max(cycle_ms_max_, ms_since(t0));
  if (failed_) {
    hold_ = p;
    compose(sr, p);
    return ref_;
  }

  project(p);
  if (reset_best_) {
    // A new path: a longer one (a detour) raises the mark without counting as
    // progress; a shorter one keeps it, so the distance made before the replan counts.
    if (std::isfinite(best_remaining_)) best_remaining_ = std::max(best_remaining_, remaining_);
    reset_best_ = false;
  }
  if (remaining_ < best_remaining_ - progress_distance_ || !std::isfinite(best_remaining_)) {
    const double gap = now - last_progress_time_;
    longest_no_progress_ = std::max(longest_no_progress_, gap);
    if (gap > stuck_time_) no_progress_time_ += gap;
    best_remaining_ = remaining_;
    last_progress_time_ = stall_since_ = now;
    next_recovery_ = 0;
  }
  if (active_ >= 0 && now >= recovery_until_) {
    active_ = -1;
    request_plan(unknown_);
    stall_since_ = now;
  }
  if (active_ < 0 && now - stall_since_ > stuck_time_) {
    ++stuck_events_;
    stall_since_ = now;
    if (next_recovery_ >= static_cast<int>(sequence_.size())) {
      std::string tried;
      for (Recovery r : sequence_) tried += std::string(tried.empty() ? "" : ", ") + recovery_name(r);
      give_up(fmt::format("no progress towards goal {} of {} at ({:.2f}, {:.2f}, {:.2f}) for {:.1f} s at ({:.2f}, "
                          "{:.2f}, {:.2f}); every recovery failed ({})",
                          goal_index_ + 1, std::max(1, seq_->goal_count()), seq_goal_[0], seq_goal_[1], seq_goal_[2],
                          now - last_progress_time_, p[0], p[1], p[2], tried.empty() ? "none configured" : tried));
      hold_ = p;
      compose(sr, p);
      return ref_;
    }
    const Recovery r = sequence_[static_cast<std::size_t>(next_recovery_++)];
    ++rec_count_[static_cast<int>(r)];
    const guidance::VoxelPlannerParams pp = planner_params(unknown_);
    switch (r) {
      case Recovery::kReplan:
        request_plan(unknown_);
        break;
      case Recovery::kReplanUnknownFree:
        request_plan(UnknownSpace::kFree);
        break;
      case Recovery::kClimb:
        active_ = static_cast<int>(r);
        recovery_until_ = now + recovery_time_;
        recovery_target_ = {p[0], p[1], std::min(p[2] + climb_height_, pp.z_max)};
        break;
      case Recovery::kBackOff: {
        active_ = static_cast<int>(r);
        recovery_until_ = now + recovery_time_;
        double dx = p[0] - ref_.goal.position[0], dy = p[1] - ref_.goal.position[1];
        double n = std::hypot(dx, dy);
        if (n < 1e-6) {
          dx = -std::cos(in.pose.yaw());
          dy = -std::sin(in.pose.yaw());
          n = 1.0;
        }
        recovery_target_ = {p[0] + back_off_distance_ * dx / n, p[1] + back_off_distance_ * dy / n, p[2]};
        break;
      }
      case Recovery::kCount:
        break;
    }
  }
  compose(sr, p);
  const double v_max = sr.speed_limit;
  const double v = governed_speed(p, v_max);
  ref_.speed_limit = v;
  const double dt = now - gov_last_time_;
  if (v < v_max - 1e-9 && dt > 0.0 && dt < 1.0) governed_time_ += dt;
  gov_last_time_ = now;
  speed_limit_min_ = std::min(speed_limit_min_, v);
  speed_limit_sum_ += v;
  ++governed_cycles_;
  return ref_;
}

std::vector<Metric> Guidance::metrics() const {
  std::vector<Metric> m;
  const double open_gap = last_time_ - last_progress_time_;
  const bool tracking = !(seq_ && (seq_->complete() || seq_->landing()));
  int total = 0;
  for (int c : rec_count_) total += c;
  m.push_back({"guidance_plans", static_cast<double>(plans_)});
  m.push_back({"guidance_plans_found", static_cast<double>(plans_found_)});
  m.push_back({"guidance_plan_budget_exhausted", static_cast<double>(budget_exhausted_)});
  m.push_back({"guidance_plan_ms_max", plan_ms_max_});
  m.push_back({"guidance_plan_ms_mean", plans_found_ + budget_exhausted_ > 0 ? plan_ms_sum_ / (plans_found_ + budget_exhausted_) : 0.0});
  m.push_back({"guidance_plan_cycles_max", static_cast<double>(plan_cycles_max_)});
  m.push_back({"guidance_plan_expansions_max", static_cast<double>(expansions_max_)});
  m.push_back({"guidance_cycle_ms_max", cycle_ms_max_});
  m.push_back({"guidance_stuck_events", static_cast<double>(stuck_events_)});
  m.push_back({"guidance_recoveries", static_cast<double>(total)});
  for (int k = 0; k < static_cast<int>(Recovery::kCount); ++k)
    m.push_back({std::string("guidance_recovery_") + recovery_name(static_cast<Recovery>(k)),
                 static_cast<double>(rec_count_[k])});
  m.push_back({"guidance_longest_no_progress_s", std::max(longest_no_progress_, tracking ? open_gap : 0.0)});
  m.push_back({"guidance_no_progress_s", no_progress_time_ + (tracking && open_gap > stuck_time_ ? open_gap : 0.0)});
  m.push_back({"guidance_failed", failed_ ? 1.0 : 0.0});
  m.push_back({"guidance_governed_s", governed_time_});
  m.push_back({"guidance_speed_limit_min", governed_cycles_ > 0 ? speed_limit_min_ : 0.0});
  m.push_back({"guidance_speed_limit_mean",
               governed_cycles_ > 0 ? speed_limit_sum_ / static_cast<double>(governed_cycles_) : 0.0});
  return m;
}

}  // namespace mppi::plugins
