// The `obstacles` cost (obstacles.hpp, obstacles_math.hpp).
//
// Hot path: per block of lanes, in chunks of kChunk lanes, step outer and
// lanes inner: the cell index of every lane's pose (vectorised arithmetic),
// then the table lookups and the collision bookkeeping; a second pass turns
// the raw step terms into per-step costs (A^(p-1)) and puts a colliding
// rollout's whole score at its colliding step.
#include "obstacles.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "mppi/costmap2d/map_io.hpp"
#include "mppi/costmap2d/params.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi::plugins {

using namespace costmap2d;
using obstacles::ObstacleParams;

// ---- parameters -------------------------------------------------------------

void ObstaclesCost::on_declare_parameters(ParameterDeclarer& p) {
  p.add("consider_footprint", &consider_footprint_, false)
      .describe(
          "check the footprint (footprint or robot_radius) where the point cost reaches the circumscribed "
          "cost; false: the cell under the robot's centre");
  p.add("cost_power", &cost_power_, 1).range(1, 8).dynamic().describe("Nav2 cost_power: the score is A^cost_power");
  p.add("near_goal_distance", &near_goal_distance_, 0.5)
      .at_least(0.0)
      .unit("m")
      .dynamic()
      .describe(cost_critic_
                    ? "within this distance of the goal the cell values are not scored (Nav2 near_goal_distance)"
                    : "within this distance of the goal the repulsion is off (Nav2 near_goal_distance)");
  if (cost_critic_) {
    collision_cost_ = 1000000.0;
    p.add("cost_weight", &cost_weight_, 3.81)
        .at_least(0.0)
        .dynamic()
        .describe("Nav2 cost_weight: the sum of the scored values times cost_weight / 254 / poses scored");
    p.add("critical_cost", &critical_cost_, 300.0)
        .at_least(0.0)
        .dynamic()
        .describe("what a pose whose centre value is at least near_collision_cost scores (Nav2 critical_cost)");
    p.add("near_collision_cost", &near_collision_cost_, 253.0)
        .range(0.0, 255.0)
        .dynamic()
        .describe("centre value from which a pose scores critical_cost (Nav2 near_collision_cost)");
    p.add("collision_cost", &collision_cost_, 1000000.0)
        .at_least(0.0)
        .dynamic()
        .describe("raw score of a rollout that collides (Nav2 collision_cost)");
    p.add("trajectory_point_step", &trajectory_point_step_, 2)
        .range(1, 1 << 20)
        .dynamic()
        .describe("every n-th pose is scored (Nav2 trajectory_point_step)");
  } else {
    p.add("repulsion_weight", &repulsion_weight_, 1.5)
        .at_least(0.0)
        .dynamic()
        .describe("weight of (inflation_radius - d) / T per step, away from the goal (Nav2 repulsion_weight)");
    p.add("critical_weight", &critical_weight_, 20.0)
        .at_least(0.0)
        .dynamic()
        .describe(
            "weight of (collision_margin_distance - d) where d < margin, and of collision_cost "
            "(Nav2 critical_weight)");
    p.add("collision_cost", &collision_cost_, 100000.0)
        .at_least(0.0)
        .dynamic()
        .describe("raw score of a rollout that collides, times critical_weight (Nav2 collision_cost)");
    p.add("collision_margin_distance", &collision_margin_distance_, 0.10)
        .at_least(0.0)
        .unit("m")
        .dynamic()
        .describe("distance to an obstacle below which critical_weight applies (Nav2 collision_margin_distance)");
    p.add("trajectory_weight", &trajectory_weight_, 0.0)
        .at_least(0.0)
        .dynamic()
        .describe(
            "weight of (inflation_radius - d) per step where d < inflation_radius, near the goal too "
            "(the MPPI comparison task's obstacle term); 0: off");
  }
  p.add("lethal_threshold", &lethal_threshold_, 254)
      .range(1, 254)
      .dynamic()
      .describe("cell values at or above this (255 aside) are collisions; 254 (LETHAL_OBSTACLE) is Nav2's rule");
  p.add("track_unknown_space", &track_unknown_space_, false)
      .describe(
          "unknown cells (and off the map) are NO_INFORMATION and not collisions; false: unknown map cells "
          "are free and off the map is a collision (Nav2 track_unknown_space)");
  p.add("inflation_radius", &inflation_radius_, 0.55)
      .at_least(0.0)
      .unit("m")
      .describe("inflation radius of the costmap and of the repulsion (Nav2 inflation layer)");
  p.add("cost_scaling_factor", &cost_scaling_factor_, 10.0)
      .at_least(0.0)
      .unit("1/m")
      .describe("exponential decay of the inflation cost (Nav2 inflation layer)");
  p.add("inscribed_radius", &inscribed_param_, -1.0)
      .at_least(-1.0)
      .unit("m")
      .describe("the robot's inscribed radius; -1: from footprint or robot_radius (0 without either)");
  p.add("circumscribed_radius", &circumscribed_param_, -1.0)
      .at_least(-1.0)
      .unit("m")
      .describe(
          "the robot's circumscribed radius (where the footprint check starts); -1: from footprint or "
          "robot_radius (0 without either)");
  p.add("footprint", &footprint_param_, Matrix{})
      .unit("m")
      .describe(
          "robot footprint polygon in the robot frame, [[x, y], [x, y], ...] (Nav2's footprint), at most 16 "
          "vertices; empty: robot_radius");
  p.add("robot_radius", &robot_radius_, 0.0)
      .at_least(0.0)
      .unit("m")
      .describe("circular robot (a 16-gon footprint) when footprint is empty");
  p.add("map_file", &map_file_, std::string())
      .describe("map_server YAML (relative to the config file) of a static costmap; empty: the pipeline's map only");
  p.add("map_values", &map_values_, std::string("occupancy"))
      .choices({"occupancy", "cost"})
      .describe(
          "occupancy: map_server's pixel rules, then Nav2's static layer; cost: a raw-mode image whose pixel "
          "values are the costmap values (graded costs)");
  p.add("use_map", &use_map_, true)
      .describe("combine the pipeline's map (InitContext map, one layer) when there is one");
  p.add("lethal_cost_threshold", &static_lethal_threshold_, 100)
      .range(0, 100)
      .describe("occupancy at or above which a map_file cell is lethal (Nav2 static layer lethal_cost_threshold)");
  p.add("trinary_costmap", &trinary_costmap_, true)
      .describe("map_file occupancy below the threshold is free; false: graded (Nav2 static layer)");
}

bool ObstaclesCost::on_validate(std::string* error) const {
  InflationParams ip;
  ip.inflation_radius = inflation_radius_;
  ip.cost_scaling_factor = cost_scaling_factor_;
  ip.inscribed_radius = 0.0;
  std::string why;
  if (!ip.validate(&why)) {
    *error = std::string(name()) + ": " + why;
    return false;
  }
  if (!footprint_param_.empty()) {
    Polygon fp;
    double a = 0.0, b = 0.0;
    if (!make_footprint(FootprintParams{footprint_param_, 0.1}, &fp, &a, &b, &why)) {
      *error = std::string(name()) + ": footprint: " + why;
      return false;
    }
    if (static_cast<int>(fp.size()) > obstacles::kMaxFootprint) {
      *error = fmt::format("{}: footprint has {} vertices, at most {} are supported; simplify the polygon", name(),
                           fp.size(), obstacles::kMaxFootprint);
      return false;
    }
  }
  if (consider_footprint_ && footprint_param_.empty() && !(robot_radius_ > 0.0)) {
    *error = std::string(name()) +
             ": consider_footprint is true but neither footprint nor robot_radius is set; give one or set "
             "consider_footprint false";
    return false;
  }
  if (map_values_ == "cost" && map_file_.empty()) {
    *error = std::string(name()) + ": map_values is 'cost' but map_file is empty; give a raw-mode map_server YAML";
    return false;
  }
  return true;
}

// ---- init -------------------------------------------------------------------

namespace {

// A raw-mode map_server image whose pixels are costmap values.
bool load_cost_image(const std::string& yaml, Costmap2D* out, std::string* error) {
  MapMetadata meta;
  if (!load_map_yaml(yaml, &meta, error)) return false;
  if (meta.mode != MapMode::kRaw) {
    *error = yaml +
             ": map_values 'cost' needs 'mode: raw' (pixel values are costs); set mode: raw or use "
             "map_values: occupancy";
    return false;
  }
  if (meta.origin[2] != 0.0) {
    *error = yaml + ": origin yaw " + std::to_string(meta.origin[2]) + " is not 0; the costmap is axis-aligned";
    return false;
  }
  Image img;
  if (!load_image(meta.image_path, &img, error)) return false;
  CostmapGeometry g;
  g.nx = img.width;
  g.ny = img.height;
  g.resolution = meta.resolution;
  g.origin_x = meta.origin[0];
  g.origin_y = meta.origin[1];
  std::string why;
  if (!g.IsValid(&why)) {
    *error = yaml + ": " + why;
    return false;
  }
  out->reset(g, FREE_SPACE);
  const int colour = img.channels >= 3 ? 3 : 1;
  for (int row = 0; row < img.height; ++row)
    for (int col = 0; col < img.width; ++col) {
      const std::uint8_t* px =
          &img.pixels[(static_cast<std::size_t>(row) * img.width + col) * static_cast<std::size_t>(img.channels)];
      double sum = 0.0;
      for (int c = 0; c < colour; ++c) sum += px[c];
      const double shade = sum / colour / img.maxval;
      long v = std::lround(shade * 255.0);
      if (meta.negate) v = 255 - v;
      out->set(col, img.height - 1 - row, static_cast<std::uint8_t>(std::clamp<long>(v, 0, 255)));
    }
  out->mark_all_dirty();
  return true;
}

}  // namespace

bool ObstaclesCost::occupancy_geometry_matches(const VoxelGrid& g) const {
  const GridGeometry& gg = g.geometry();
  return gg.size[0] == base_.nx() && gg.size[1] == base_.ny() && gg.size[2] == 1;
}

std::uint8_t ObstaclesCost::combine(std::size_t i) const {
  const UnknownPolicy pol = track_unknown_space_ ? UnknownPolicy::kUnknown : UnknownPolicy::kFree;
  const std::uint8_t o = map_ ? occupancy_to_cost(static_cast<Cell>(mirror_.cells()[i]), pol) : FREE_SPACE;
  if (!has_static_) return o;
  const std::uint8_t s = static_.data()[i];
  if (!map_ || o == NO_INFORMATION) return s;
  if (s == NO_INFORMATION) return o;
  return std::max(s, o);
}

void ObstaclesCost::on_init(const InitContext& ctx) {
  const Dynamics* dyn = ctx.dynamics;
  if (!dyn) throw PluginError(std::string(name()) + " needs the pipeline's dynamics (none given at init)");
  std::string why;
  if (!dyn->bind_pose_layout(&why)) throw PluginError(std::string(name()) + ": " + why);
  const PoseLayout& pl = dyn->pose_layout();
  if (pl.x < 0 || pl.y < 0)
    throw PluginError(std::string(name()) + " needs a planar position (x, y) in the dynamics' pose layout");
  P_.ix = pl.x;
  P_.iy = pl.y;
  P_.iyaw = pl.yaw;
  if (consider_footprint_ && P_.iyaw < 0)
    throw PluginError(std::string(name()) +
                      ": consider_footprint needs the heading, but the dynamics' pose layout has none; "
                      "use a model with theta or set consider_footprint false");
  horizon_ = ctx.horizon;
  ext_vehicle_[0] = ctx.reference_extension("vehicle_x");
  ext_vehicle_[1] = ctx.reference_extension("vehicle_y");

  // Footprint and radii.
  footprint_.clear();
  double fin = 0.0, fcirc = 0.0;
  if (!footprint_param_.empty()) {
    if (!make_footprint(FootprintParams{footprint_param_, 0.1}, &footprint_, &fin, &fcirc, &why))
      throw PluginError(std::string(name()) + ": footprint: " + why);
  } else if (robot_radius_ > 0.0) {
    for (int i = 0; i < 16; ++i) {
      const double a = 2.0 * M_PI * i / 16.0;
      footprint_.push_back({robot_radius_ * std::cos(a), robot_radius_ * std::sin(a)});
    }
    fin = fcirc = robot_radius_;
  }
  inscribed_ = inscribed_param_ >= 0.0 ? inscribed_param_ : fin;
  circumscribed_ = circumscribed_param_ >= 0.0 ? circumscribed_param_ : fcirc;
  if (inscribed_ > inflation_radius_ && inflation_radius_ > 0.0)
    throw PluginError(
        fmt::format("{}: inscribed radius {} m exceeds inflation_radius {} m; raise "
                    "inflation_radius (Nav2 needs it at least the inscribed radius)",
                    name(), inscribed_, inflation_radius_));

  // Sources.
  map_ = use_map_ ? ctx.map : nullptr;
  has_static_ = false;
  if (!map_file_.empty()) {
    std::filesystem::path path(map_file_);
    if (path.is_relative() && !ctx.config_dir.empty()) path = std::filesystem::path(ctx.config_dir) / path;
    bool ok;
    if (map_values_ == "cost") {
      ok = load_cost_image(path.string(), &static_, &why);
    } else {
      StaticLayerOptions so;
      so.lethal_threshold = static_lethal_threshold_;
      so.trinary_costmap = trinary_costmap_;
      so.track_unknown_space = track_unknown_space_;
      ok = load_costmap(path.string(), so, &static_, &why);
    }
    if (!ok) throw PluginError(std::string(name()) + ": map_file: " + why);
    has_static_ = true;
  }
  CostmapGeometry g;
  if (map_) {
    const GridGeometry& gg = map_->geometry();
    if (gg.size[2] != 1)
      throw PluginError(
          fmt::format("{}: the pipeline's map has {} layers; a ground costmap needs one "
                      "(nz = 1), or set use_map false and give map_file",
                      name(), gg.size[2]));
    if (gg.resolution[0] != gg.resolution[1])
      throw PluginError(std::string(name()) +
                        ": the pipeline's map has different x and y resolutions; a costmap needs square cells");
    g.nx = gg.size[0];
    g.ny = gg.size[1];
    g.resolution = gg.resolution[0];
    g.origin_x = gg.origin[0];
    g.origin_y = gg.origin[1];
    if (has_static_ && !(static_.geometry() == g))
      throw PluginError(
          fmt::format("{}: map_file is {} x {} cells of {} m at ({}, {}) but the pipeline's map is {} x {} of {} m at "
                      "({}, {}); use one geometry or set use_map false",
                      name(), static_.nx(), static_.ny(), static_.resolution(), static_.origin_x(), static_.origin_y(),
                      g.nx, g.ny, g.resolution, g.origin_x, g.origin_y));
  } else if (has_static_) {
    g = static_.geometry();
  } else {
    throw PluginError(std::string(name()) +
                      " needs a costmap: the pipeline's map (a map source) or map_file; give map_file or "
                      "add a map source");
  }
  base_.reset(g, FREE_SPACE);
  if (map_)
    mirror_.reset(*map_);
  else
    mirror_.clear();
  rebuild_costmap();
  rebuild_params();
  if (ctx.reference) set_reference(*ctx.reference);
}

void ObstaclesCost::rebuild_costmap() {
  std::uint8_t* d = base_.mutable_data();
  for (std::size_t i = 0; i < base_.cell_count(); ++i) d[i] = combine(i);
  base_.mark_all_dirty();
  base_.set_outside(NO_INFORMATION);  // off the map (the lookups decide it themselves)
  InflationParams ip;
  ip.inflation_radius = inflation_radius_;
  ip.cost_scaling_factor = cost_scaling_factor_;
  ip.inscribed_radius = inscribed_;
  inflation_.set_params(ip);
  inflation_.inflate(base_, &inflated_);
  base_.clear_changes();
}

void ObstaclesCost::refresh_map() {
  if (!map_ || !occupancy_geometry_matches(*map_)) return;  // the geometry is fixed at init
  std::uint8_t* d = base_.mutable_data();
  const std::vector<Window>& changed = mirror_.sync(*map_, [&](std::size_t i) { d[i] = combine(i); });
  if (!changed.empty()) inflation_.update(base_, changed, &inflated_);
}

bool ObstaclesCost::on_parameter_changed(const std::string& name, std::string* error) {
  if (!on_validate(error)) return false;
  if (name == "lethal_threshold" || name == "cost_power" || name == "repulsion_weight" || name == "critical_weight" ||
      name == "collision_cost" || name == "collision_margin_distance" || name == "near_goal_distance" ||
      name == "trajectory_weight" || name == "cost_weight" || name == "critical_cost" ||
      name == "near_collision_cost" || name == "trajectory_point_step") {
    rebuild_params();
    return true;
  }
  *error = std::string(this->name()) + ": " + name + " is fixed after init";
  return false;
}

// ---- per cycle --------------------------------------------------------------

namespace {

bool is_collision(int c, bool consider_footprint, bool track_unknown, int lethal_threshold) {
  if (c == NO_INFORMATION) return !track_unknown;
  if (c == LETHAL_OBSTACLE) return true;
  if (c == INSCRIBED_INFLATED_OBSTACLE && !consider_footprint) return true;
  return c >= lethal_threshold;
}

}  // namespace

void ObstaclesCost::build_tables() {
  obstacles::ObstacleTables& tb = P_.tables;
  const double s = cost_scaling_factor_, r = inscribed_, margin = collision_margin_distance_;
  const double infl = inflation_radius_;
  const double inv_T = horizon_ > 0 ? 1.0 / horizon_ : 0.0;
  // CostCritic: the sum over the poses scored, times cost_weight / 254 / their number.
  const int step = std::max(trajectory_point_step_, 1);
  const int scored = horizon_ > 0 ? (horizon_ - 1) / step + 1 : 1;
  const double cc_scale = cost_weight_ / 254.0 / scored;
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 256; ++c) {
      const bool coll = c > 0 && is_collision(c, consider_footprint_, track_unknown_space_, lethal_threshold_);
      tb.collide[f][c] = coll ? 1 : 0;
      for (int g = 0; g < 2; ++g) {
        double a = 0.0;
        if (cost_critic_) {
          if (c > 0 && !coll) a = (c >= near_collision_cost_ ? critical_cost_ : (g == 0 ? c : 0.0)) * cc_scale;
        } else if (c > 0 && !coll && infl > 0.0 && s > 0.0) {
          double d = (s * r - std::log(static_cast<double>(c)) + std::log(253.0)) / s;
          if (f == 0) d -= r;
          if (d < margin) a += critical_weight_ * (margin - d);
          if (g == 0) a += repulsion_weight_ * (infl - d) * inv_T;
          if (d < infl) a += trajectory_weight_ * (infl - d);
        }
        tb.term[f][g][c] = static_cast<float>(a);
      }
    }
}

void ObstaclesCost::rebuild_params() {
  ObstacleParams& P = P_;
  P.power = cost_power_;
  P.consider_footprint = consider_footprint_ ? 1 : 0;
  P.footprint_size = static_cast<int>(std::min<std::size_t>(footprint_.size(), obstacles::kMaxFootprint));
  for (int i = 0; i < P.footprint_size; ++i) {
    P.fp_x[i] = static_cast<float>(footprint_[static_cast<std::size_t>(i)].x);
    P.fp_y[i] = static_cast<float>(footprint_[static_cast<std::size_t>(i)].y);
  }
  InflationParams ip;
  ip.inflation_radius = inflation_radius_;
  ip.cost_scaling_factor = cost_scaling_factor_;
  ip.inscribed_radius = inscribed_;
  // Nav2: computeCost(circumscribed / resolution); below 1 (no inflation there): footprint everywhere.
  P.possible_collision_cost =
      inflation_radius_ > 0.0 && circumscribed_ <= inflation_radius_
          ? static_cast<float>(inflation_cost(circumscribed_ / base_.resolution(), base_.resolution(), ip))
          : 0.f;
  P.kind = cost_critic_ ? obstacles::kCostCritic : obstacles::kObstaclesCritic;
  P.point_step = cost_critic_ ? std::max(trajectory_point_step_, 1) : 1;
  {
    const int scored = horizon_ > 0 ? (horizon_ - 1) / P.point_step + 1 : 1;
    P.collision_score = static_cast<float>(cost_critic_ ? collision_cost_ * cost_weight_ / 254.0 / scored
                                                        : critical_weight_ * collision_cost_);
  }
  P.near_goal_distance = static_cast<float>(near_goal_distance_);
  build_tables();
  const Reference& r = reference_;
  const bool has_path = r.path != nullptr && r.path_size > 0;
  const Pose& goal = has_path ? r.path[r.path_size - 1] : r.goal;
  P.gx = static_cast<float>(goal.position[0]);
  P.gy = static_cast<float>(goal.position[1]);
  if (ext_vehicle_[0] >= 0 && ext_vehicle_[1] >= 0) {
    P.gate = obstacles::kGateHost;
    P.near = obstacles::near_goal(P, r.extension[static_cast<std::size_t>(ext_vehicle_[0])],
                                  r.extension[static_cast<std::size_t>(ext_vehicle_[1])])
                 ? 1
                 : 0;
  } else {
    P.gate = obstacles::kGateLane;
    P.near = 0;
  }
}

void ObstaclesCost::set_reference(const Reference& ref) {
  Cost::set_reference(ref);
  refresh_map();
  const Reference& r = reference_;
  const bool has_path = r.path != nullptr && r.path_size > 0;
  const Pose& goal = has_path ? r.path[r.path_size - 1] : r.goal;
  P_.gx = static_cast<float>(goal.position[0]);
  P_.gy = static_cast<float>(goal.position[1]);
  if (P_.gate == obstacles::kGateHost)
    P_.near = obstacles::near_goal(P_, r.extension[static_cast<std::size_t>(ext_vehicle_[0])],
                                   r.extension[static_cast<std::size_t>(ext_vehicle_[1])])
                  ? 1
                  : 0;
}

// ---- hot path ---------------------------------------------------------------

void ObstaclesCost::running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                                 int stride) const {
  (void)u;
  const ObstacleParams& P = P_;
  const int T = x.steps;
  const DeviceCostmapView m = inflated_.view();
  const obstacles::ObstacleTables& tb = P.tables;
  const bool fp = P.consider_footprint && P.footprint_size >= 3;
  const float* term0 = &tb.term[0][0][0];
  const float* term1 = &tb.term[1][0][0];
  const float fnx = static_cast<float>(m.nx), fny = static_cast<float>(m.ny);
  for (int l0 = 0; l0 < x.lanes; l0 += kChunk) {
    const int n = std::min(kChunk, x.lanes - l0);
    int g[kChunk];        // 0: away from the goal, 1: near it
    int hit[kChunk];      // colliding step, T: none
    float total[kChunk];  // A
    int idx[kChunk];      // cell index, -1 off the map
    int val[kChunk];      // cell value
    int col[kChunk];
    float term[kChunk], f[kChunk];
    for (int k = 0; k < n; ++k) {
      hit[k] = T;
      total[k] = 0.f;
      g[k] = P.gate == obstacles::kGateHost ? P.near : 0;
    }
    if (P.gate == obstacles::kGateLane && T > 0) {
      const float* x0 = x.at(0, P.ix) + l0;
      const float* y0 = x.at(0, P.iy) + l0;
      for (int k = 0; k < n; ++k) g[k] = obstacles::near_goal(P, x0[k], y0[k]) ? 1 : 0;
    }
    for (int t = 0; t < T; ++t) {
      float* o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
      const float* px = x.at(t, P.ix) + l0;
      const float* py = x.at(t, P.iy) + l0;
      if (t % P.point_step != 0) {
        for (int k = 0; k < n; ++k) o[k] = 0.f;
      } else if (!fp) {
        // Cell indices (vectorised, branch-free): the arithmetic of costmap2d::cost_at(); off the map
        // the table index of NO_INFORMATION.
        for (int k = 0; k < n; ++k) {
          const float fx = (px[k] - m.origin_x) * m.inv_resolution;
          const float fy = (py[k] - m.origin_y) * m.inv_resolution;
          const bool on = (fx >= 0.f) & (fy >= 0.f) & (fx < fnx) & (fy < fny);
          const float cx = std::min(std::max(fx, 0.f), fnx - 1.f), cy = std::min(std::max(fy, 0.f), fny - 1.f);
          const int i = static_cast<int>(cy) * m.nx + static_cast<int>(cx);
          idx[k] = on ? i : -1;
        }
        // The lookups (gathers).
        for (int k = 0; k < n; ++k) val[k] = idx[k] >= 0 ? m.cells[idx[k]] : NO_INFORMATION;
        for (int k = 0; k < n; ++k) {
          const int c = val[k];
          col[k] = tb.collide[0][c];
          term[k] = tb.term[0][g[k]][c];
        }
        // The bookkeeping (vectorised): the walk ends at the first collision.
        for (int k = 0; k < n; ++k) {
          const int live = t < hit[k];
          const int coll = live & col[k];
          hit[k] += (t - hit[k]) * coll;
          const float a = term[k] * static_cast<float>(live - coll);
          total[k] += a;
          o[k] = a;
        }
      } else {
        const float* ph = x.at(t, P.iyaw) + l0;
        for (int k = 0; k < n; ++k) {
          float a = 0.f;
          if (t < hit[k] && obstacles::eval_pose(m, P, term0, term1, px[k], py[k], ph[k], g[k], &a)) hit[k] = t;
          total[k] += a;
          o[k] = a;
        }
      }
    }
    // Raw terms to per-step costs: A^(p-1) (p > 1); a colliding rollout's whole score at its step.
    float hit_score = P.collision_score;
    for (int i = 1; i < P.power; ++i) hit_score *= P.collision_score;
    if (P.power > 1)
      for (int k = 0; k < n; ++k) f[k] = obstacles::power_factor(P.power, total[k]);
    else
      for (int k = 0; k < n; ++k) f[k] = 1.f;
    bool any_hit = false;
    for (int k = 0; k < n; ++k) any_hit |= hit[k] < T;
    if (!any_hit && P.power == 1) continue;
    for (int t = 0; t < T; ++t) {
      float* o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
      for (int k = 0; k < n; ++k) {
        const float hm = static_cast<float>(hit[k] < T);
        o[k] = o[k] * f[k] * (1.f - hm) + hit_score * static_cast<float>(hit[k] == t);
      }
    }
  }
}

}  // namespace mppi::plugins
