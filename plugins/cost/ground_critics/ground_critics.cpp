// The ground-robot critics (see ground_critics.hpp and ground_critics_math.hpp).
//
// Hot path: per block of lanes, in chunks of kChunk lanes, the raw terms c_t
// are written into `out` (step outer, lanes inner, one shared term function),
// then scaled per lane by cost_weight^p * A^(p-1); path_align walks each
// rollout along the path (a data-dependent loop per lane). set_reference()
// derives the cycle's values (goal, target pose, activation) without
// allocating: the path is copied into a buffer sized at init.
#include "ground_critics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "mppi/dynamics.hpp"

namespace mppi::plugins {

using namespace ground;

namespace {

bool is_path_kind(int kind) { return kind == kPathFollow || kind == kPathAlign || kind == kPathAngle; }

std::string names_of(const VectorSpec& s) {
  std::string r;
  for (const auto& e : s.elements) r += (r.empty() ? "" : ", ") + e.name;
  return r;
}

alignas(32) const float kZeros[GroundCritic::kChunk] = {};

// The raw terms c_t of critic K for lanes l0..l0+n of every step into out
// (0 where the lane's gate is closed): step outer, lanes inner.
template <int K>
void terms(const CriticParams& P, const BatchView<const float>& x, const BatchView<const float>& u, float* out,
           int stride, int l0, int n, const float* open) {
  const float inv_T = 1.f / static_cast<float>(x.steps);
  const auto vel = [&](int a, int t) -> const float* {
    if (P.vsrc[a] == kFromState) return x.at(t, P.vidx[a]) + l0;
    if (P.vsrc[a] == kFromControl) return u.at(t, P.vidx[a]) + l0;
    return kZeros;
  };
  for (int t = 0; t < x.steps; ++t) {
    float* __restrict o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
    const float* __restrict px = x.at(t, P.ix) + l0;
    const float* __restrict py = x.at(t, P.iy) + l0;
    const float* __restrict ph = P.iyaw >= 0 ? x.at(t, P.iyaw) + l0 : kZeros;
    const float* __restrict vx = vel(0, t);
    const float* __restrict vy = vel(1, t);
    const float* __restrict wz = vel(2, t);
    for (int k = 0; k < n; ++k) {
      const float c = term<K>(P, px[k], py[k], ph[k], vx[k], vy[k], wz[k], inv_T);
      o[k] = open[k] != 0.f ? c : 0.f;
    }
  }
}

int find_element(const VectorSpec& s, const char* name) {
  for (int i = 0; i < s.size(); ++i)
    if (s.elements[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

}  // namespace

// ---- parameters -------------------------------------------------------------

void GroundCritic::declare_weight(ParameterDeclarer& p, double weight) {
  p.add("cost_weight", &cost_weight_, weight).at_least(0.0).dynamic()
      .describe("Nav2 cost_weight: the critic's score is (cost_weight * term)^cost_power");
  p.add("cost_power", &cost_power_, 1).range(1, 8).dynamic().describe("Nav2 cost_power: power order of the term");
}

void GroundCritic::declare_threshold(ParameterDeclarer& p, const char* name, double def, const char* what) {
  p.add(name, &threshold_, def).at_least(0.0).unit("m").dynamic().describe(what);
}

void GroundCritic::declare_path_capacity(ParameterDeclarer& p) {
  p.add("path_capacity", &path_capacity_, 1024).range(2, 1 << 20)
      .describe("poses of Reference::path this critic reads (a longer path keeps its first poses); "
                "equal to controller.reference_path_capacity, both backends read the same poses");
}

void GroundCritic::on_declare_parameters(ParameterDeclarer& p) { declare_critic(p); }

bool GroundCritic::on_validate(std::string* error) const {
  if (!std::isfinite(cost_weight_) || !std::isfinite(threshold_)) {
    *error = fmt::format("{}: cost_weight and the thresholds must be finite", critic_name());
    return false;
  }
  return validate_critic(error);
}

void ConstraintCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 4.0);
  p.add("vx_max", &vx_max_, 0.5).unit("m/s").dynamic().describe("forward speed limit (Nav2 vx_max)");
  p.add("vx_min", &vx_min_, -0.35).unit("m/s").dynamic()
      .describe("reverse speed limit, negative for reversing (Nav2 vx_min)");
  p.add("vy_max", &vy_max_, 0.5).at_least(0.0).unit("m/s").dynamic()
      .describe("lateral speed limit |vy|, used when the model has vy (Nav2 vy_max)");
  p.add("wz_max", &wz_max_, 1.9).at_least(0.0).unit("rad/s").dynamic()
      .describe("yaw rate limit |wz|, used when the model has wz (Nav2 wz_max; Nav2's critic leaves "
                "wz to the control bounds, where it is zero)");
}

bool ConstraintCritic::validate_critic(std::string* error) const {
  if (!(vx_min_ <= vx_max_) || !std::isfinite(vx_min_) || !std::isfinite(vx_max_)) {
    *error = fmt::format("constraint: vx_min ({}) must be finite and at most vx_max ({})", vx_min_, vx_max_);
    return false;
  }
  return true;
}

void GoalCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 5.0);
  declare_threshold(p, "threshold_to_consider", 1.4, "the critic is on within this distance of the goal");
}

void GoalAngleCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 3.0);
  declare_threshold(p, "threshold_to_consider", 0.5, "the critic is on within this distance of the goal");
  p.add("symmetric_yaw_tolerance", &symmetric_yaw_tolerance_, false).dynamic()
      .describe("the goal heading or its reverse, whichever is closer (a symmetric robot)");
}

void PathFollowCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 5.0);
  declare_threshold(p, "threshold_to_consider", 1.4, "the critic is off within this distance of the goal");
  p.add("offset_from_furthest", &offset_from_furthest_, 6).range(0, 1 << 20).dynamic()
      .describe("path poses beyond the furthest one the trajectories reach: the pose the final states are pulled to");
  declare_path_capacity(p);
}

void PathAlignCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 10.0);
  declare_threshold(p, "threshold_to_consider", 0.5, "the critic is off within this distance of the goal");
  p.add("offset_from_furthest", &offset_from_furthest_, 20).range(0, 1 << 20).dynamic()
      .describe("the critic is on only when the trajectories reach at least this many path poses ahead");
  p.add("trajectory_point_step", &trajectory_point_step_, 4).range(1, 1 << 20).dynamic()
      .describe("every n-th trajectory point is compared with the path");
  p.add("max_path_occupancy_ratio", &max_path_occupancy_ratio_, 0.07).range(0.0, 1.0)
      .describe("accepted for Nav2 configurations and ignored: without a costmap every path pose counts as free");
  p.add("use_path_orientations", &use_path_orientations_, false)
      .describe("add the heading difference to each point's distance from the path");
  declare_path_capacity(p);
}

void PathAngleCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 2.2);
  declare_threshold(p, "threshold_to_consider", 0.5, "the critic is off within this distance of the goal");
  p.add("offset_from_furthest", &offset_from_furthest_, 4).range(0, 1 << 20).dynamic()
      .describe("path poses beyond the furthest one the trajectories reach: the pose whose bearing is scored");
  p.add("max_angle_to_furthest", &max_angle_to_furthest_, 0.785398).range(0.0, 3.14159266).unit("rad").dynamic()
      .describe("the critic is on only while the vehicle's heading is this far from the bearing to that pose");
  p.add("mode", &mode_, 0).range(0, 2).dynamic()
      .describe("0: forward preference; 1: no directional preference (heading or its reverse); "
                "2: the direction the path's orientations ask for");
  declare_path_capacity(p);
}

void PreferForwardCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 5.0);
  declare_threshold(p, "threshold_to_consider", 0.5, "the critic is off within this distance of the goal");
}

void TwirlingCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 10.0);
  declare_threshold(p, "xy_goal_tolerance", 0.25,
                    "the critic is off within this distance of the goal (Nav2: the goal checker's tolerance)");
}

void VelocityDeadbandCritic::declare_critic(ParameterDeclarer& p) {
  declare_weight(p, 35.0);
  p.add("deadband_velocities", &deadband_, std::vector<double>{0.0, 0.0, 0.0}).size(3).at_least(0.0).dynamic()
      .describe("[vx, vy, wz] magnitudes below which a velocity is penalised (zeros: no action; vy only for a "
                "model with vy)");
}

bool VelocityDeadbandCritic::validate_critic(std::string* error) const {
  if (deadband_.size() != 3) {
    *error = fmt::format("velocity_deadband: deadband_velocities needs 3 values [vx, vy, wz], got {}",
                         deadband_.size());
    return false;
  }
  return true;
}

// ---- init -------------------------------------------------------------------

void GroundCritic::on_init(const InitContext& ctx) {
  const char* name = critic_name();
  const Dynamics* dyn = ctx.dynamics;
  if (!dyn) throw PluginError(fmt::format("{} needs the pipeline's dynamics (none given at init)", name));
  std::string why;
  if (!dyn->bind_pose_layout(&why)) throw PluginError(fmt::format("{}: {}", name, why));
  const PoseLayout& pl = dyn->pose_layout();
  P_.ix = pl.x;
  P_.iy = pl.y;
  P_.iyaw = pl.yaw;
  if (P_.ix < 0 || P_.iy < 0)
    throw PluginError(fmt::format("{} needs a planar position (x, y) in the pose layout of the dynamics", name));
  if ((needs() & kNeedYaw) && P_.iyaw < 0)
    throw PluginError(fmt::format("{} needs the heading but the dynamics' pose layout has none (state [{}]); "
                                  "use a model with a heading element (theta, yaw)",
                                  name, names_of(dyn->state_spec())));
  static const char* kVel[3] = {"vx", "vy", "wz"};
  static const unsigned kBit[3] = {kNeedVx, kNeedVy, kNeedWz};
  for (int a = 0; a < 3; ++a) {
    P_.vsrc[a] = kAbsent;
    P_.vidx[a] = -1;
    if (!((needs() | optional()) & kBit[a])) continue;
    int i = find_element(dyn->state_spec(), kVel[a]);
    if (i >= 0) {
      P_.vsrc[a] = kFromState;
      P_.vidx[a] = i;
    } else if ((i = find_element(dyn->control_spec(), kVel[a])) >= 0) {
      P_.vsrc[a] = kFromControl;
      P_.vidx[a] = i;
    } else if (needs() & kBit[a]) {
      throw PluginError(fmt::format("{} needs the velocity '{}', which is neither a state (state [{}]) nor a "
                                    "control (control [{}]) of the dynamics; use a model with an element named '{}'",
                                    name, kVel[a], names_of(dyn->state_spec()), names_of(dyn->control_spec()),
                                    kVel[a]));
    }
  }
  P_.walk_from_path = find_element(dyn->state_spec(), "delay_pending") >= 0 ? 1 : 0;
  horizon_ = ctx.horizon;
  dt_ = ctx.dt;
  P_.dt = static_cast<float>(ctx.dt);
  ext_vehicle_[0] = ctx.reference_extension("vehicle_x");
  ext_vehicle_[1] = ctx.reference_extension("vehicle_y");
  ext_vehicle_[2] = ctx.reference_extension("vehicle_yaw");
  ext_path_index_ = ctx.reference_extension("path_index");
  path_.assign(is_path_kind(P_.kind) ? static_cast<std::size_t>(path_capacity_) * 4 : 0, 0.f);
  path_n_ = 0;
  path_seen_ = false;
  if (ctx.reference) set_reference(*ctx.reference);
  else rebuild();
}

bool GroundCritic::on_parameter_changed(const std::string&, std::string* error) {
  if (!on_validate(error)) return false;
  rebuild();
  return true;
}

// ---- per cycle --------------------------------------------------------------

void GroundCritic::set_reference(const Reference& ref) {
  Cost::set_reference(ref);
  if (is_path_kind(P_.kind) && (!path_seen_ || ref.path_version != path_version_)) {
    path_seen_ = true;
    path_version_ = ref.path_version;
    const int given = ref.path ? std::max(ref.path_size, 0) : 0;
    path_n_ = std::min(given, path_capacity_);
    for (int i = 0; i < path_n_; ++i) {
      const Pose& q = ref.path[i];
      float* o = &path_[static_cast<std::size_t>(i) * 4];
      o[0] = static_cast<float>(q.position[0]);
      o[1] = static_cast<float>(q.position[1]);
      o[2] = static_cast<float>(q.position[2]);
      o[3] = static_cast<float>(q.yaw());
    }
  }
  rebuild();
}

int GroundCritic::nearest_path_pose(float x, float y) const {
  const Reference& r = reference_;
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < r.path_size; ++i) {
    const double dx = r.path[i].position[0] - x, dy = r.path[i].position[1] - y;
    const double d = dx * dx + dy * dy;
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

int GroundCritic::pose_beyond(int from, double reach) const {
  const Reference& r = reference_;
  double s = 0.0;
  int i = from;
  while (i + 1 < r.path_size && s < reach) {
    const double dx = r.path[i + 1].position[0] - r.path[i].position[0];
    const double dy = r.path[i + 1].position[1] - r.path[i].position[1];
    s += std::sqrt(dx * dx + dy * dy);
    ++i;
  }
  return i;
}

double GroundCritic::remaining_length(int from) const {
  const Reference& r = reference_;
  double s = 0.0;
  for (int i = std::max(from, 0); i + 1 < r.path_size; ++i) {
    const double dx = r.path[i + 1].position[0] - r.path[i].position[0];
    const double dy = r.path[i + 1].position[1] - r.path[i].position[1];
    s += std::sqrt(dx * dx + dy * dy);
  }
  return s;
}

void GroundCritic::rebuild() {
  CriticParams& P = P_;
  const Reference& r = reference_;
  const int kind = P.kind;
  P.weight = static_cast<float>(cost_weight_);
  P.power = cost_power_;
  P.threshold = static_cast<float>(threshold_);
  // The reference's speed limit below vx_max scales every velocity limit alike (Nav2's speed limit).
  const double f = (r.speed_limit > 0.0 && vx_max_ > 0.0 && r.speed_limit < vx_max_) ? r.speed_limit / vx_max_ : 1.0;
  P.vx_max = static_cast<float>(vx_max_ * f);
  P.vx_min = static_cast<float>(vx_min_ * f);
  P.vy_max = static_cast<float>(vy_max_ * f);
  P.wz_max = static_cast<float>(wz_max_ * f);
  for (int a = 0; a < 3; ++a) P.deadband[a] = deadband_.size() == 3 ? static_cast<float>(deadband_[a]) : 0.f;
  P.symmetric = symmetric_yaw_tolerance_ ? 1 : 0;
  P.mode = mode_;
  P.max_angle = static_cast<float>(max_angle_to_furthest_);
  P.point_step = std::max(trajectory_point_step_, 1);
  P.use_orientations = use_path_orientations_ ? 1 : 0;

  // The goal: the path's last pose (Nav2 scores against the plan's end), else Reference::goal.
  const bool has_path = r.path != nullptr && r.path_size > 0;
  const Pose& goal = has_path ? r.path[r.path_size - 1] : r.goal;
  P.gx = static_cast<float>(goal.position[0]);
  P.gy = static_cast<float>(goal.position[1]);
  P.gyaw = static_cast<float>(goal.yaw());

  // The vehicle: from the provider's extension values when it declares them.
  const auto ext = [&r](int i) { return r.extension[static_cast<std::size_t>(i)]; };
  const bool vehicle = ext_vehicle_[0] >= 0 && ext_vehicle_[1] >= 0;
  const bool vehicle_yaw = vehicle && ext_vehicle_[2] >= 0;
  const float vx = vehicle ? ext(ext_vehicle_[0]) : 0.f, vy = vehicle ? ext(ext_vehicle_[1]) : 0.f;
  const float vyaw = vehicle_yaw ? ext(ext_vehicle_[2]) : 0.f;
  // The first path pose ahead of the vehicle (Nav2's path starts there): the provider's progress
  // along the path, else the pose nearest to the vehicle.
  int start = 0;
  if (has_path) {
    if (ext_path_index_ >= 0) start = static_cast<int>(std::lround(ext(ext_path_index_)));
    else if (vehicle) start = nearest_path_pose(vx, vy);
    start = std::clamp(start, 0, r.path_size - 1);
  }

  bool enabled = true;
  P.sense = (kind == kGoal || kind == kGoalAngle) ? kActiveNear : kActiveFar;
  if (kind == kGoalAngle) enabled = r.goal_orientation;
  if (is_path_kind(kind)) {
    const int n = path_n_;
    enabled = has_path && n >= 2;
    if (enabled) {
      start = std::min(start, n - 1);
      // The furthest pose the trajectories reach: the arc length the vehicle covers over the
      // horizon at the reference's speed limit.
      const int furthest = std::min(pose_beyond(start, r.speed_limit * horizon_ * dt_), n - 1);
      const int target = static_cast<int>(
          std::min<long long>(static_cast<long long>(furthest) + offset_from_furthest_, n - 1));
      P.tx = path_[static_cast<std::size_t>(target) * 4];
      P.ty = path_[static_cast<std::size_t>(target) * 4 + 1];
      P.tyaw = path_[static_cast<std::size_t>(target) * 4 + 3];
      P.path_start = start;
      P.path_size = n;
      if (kind == kPathAlign && furthest - start < offset_from_furthest_) enabled = false;
    }
  }

  if (!enabled) {
    P.gate = kGateHost;
    P.active = 0;
  } else if (kind == kConstraint || kind == kVelocityDeadband) {
    P.gate = kGateNone;
    P.active = 1;
  } else if (vehicle && (kind != kPathAngle || vehicle_yaw)) {
    P.gate = kGateHost;
    P.active = gate_open(P, vx, vy, vyaw) ? 1 : 0;
  } else if (has_path && ext_path_index_ >= 0 && kind != kPathAngle) {
    // Nav2's rule on the path: the length of the path still ahead against the threshold.
    const bool near = remaining_length(start) < threshold_;
    P.gate = kGateHost;
    P.active = (P.sense == kActiveNear ? near : !near) ? 1 : 0;
  } else {
    P.gate = kGateLane;
    P.active = 1;
  }
}

// ---- hot path ---------------------------------------------------------------

void GroundCritic::running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                                int stride) const {
  const CriticParams& P = P_;
  const int T = x.steps;
  for (int t = 0; t < T; ++t) std::fill(out + static_cast<std::ptrdiff_t>(t) * stride,
                                        out + static_cast<std::ptrdiff_t>(t) * stride + x.lanes, 0.f);
  if (T == 0 || (P.gate == kGateHost && !P.active)) return;
  const float* path = path_.data();
  for (int l0 = 0; l0 < x.lanes; l0 += kChunk) {
    const int n = std::min(kChunk, x.lanes - l0);
    float open[kChunk];  // 1: the lane's gate is open
    for (int k = 0; k < n; ++k) open[k] = 1.f;
    if (P.gate == kGateLane) {
      const float* x0 = x.at(0, P.ix) + l0;
      const float* y0 = x.at(0, P.iy) + l0;
      const float* h0 = P.iyaw >= 0 ? x.at(0, P.iyaw) + l0 : kZeros;
      for (int k = 0; k < n; ++k) open[k] = gate_open(P, x0[k], y0[k], h0[k]) ? 1.f : 0.f;
    }
    if (P.kind == kPathFollow) {
      float* o = out + static_cast<std::ptrdiff_t>(T - 1) * stride + l0;
      const float* xs = x.at(T - 1, P.ix) + l0;
      const float* ys = x.at(T - 1, P.iy) + l0;
      for (int k = 0; k < n; ++k) o[k] = open[k] != 0.f ? follow_terminal(P, xs[k], ys[k]) : 0.f;
      continue;
    }
    if (P.kind == kPathAlign) {
      const int samples = align_samples(P, T);
      if (samples == 0) continue;
      const float inv_s = 1.f / static_cast<float>(samples);
      for (int k = 0; k < n; ++k) {
        if (open[k] == 0.f) continue;
        const int l = l0 + k;
        AlignWalk w;
        align_begin(P, path, P.path_size, x(0, P.ix, l), x(0, P.iy, l), &w);
        for (int s = 1; s <= samples; ++s) {
          const int t = s * P.point_step;
          out[static_cast<std::ptrdiff_t>(t) * stride + l] =
              align_sample(P, path, P.path_size, x(t, P.ix, l), x(t, P.iy, l), P.iyaw >= 0 ? x(t, P.iyaw, l) : 0.f,
                           inv_s, &w);
        }
      }
    } else {
      switch (P.kind) {
        case kConstraint: terms<kConstraint>(P, x, u, out, stride, l0, n, open); break;
        case kGoal: terms<kGoal>(P, x, u, out, stride, l0, n, open); break;
        case kGoalAngle: terms<kGoalAngle>(P, x, u, out, stride, l0, n, open); break;
        case kPathAngle: terms<kPathAngle>(P, x, u, out, stride, l0, n, open); break;
        case kPreferForward: terms<kPreferForward>(P, x, u, out, stride, l0, n, open); break;
        case kTwirling: terms<kTwirling>(P, x, u, out, stride, l0, n, open); break;
        case kVelocityDeadband: terms<kVelocityDeadband>(P, x, u, out, stride, l0, n, open); break;
        default: break;
      }
    }
    // Raw terms to per-step costs: cost_weight^p * A^(p-1), A the rollout's sum.
    if (P.power > 1) {
      float f[kChunk];
      for (int k = 0; k < n; ++k) f[k] = 0.f;
      for (int t = 0; t < T; ++t) {
        const float* o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
        for (int k = 0; k < n; ++k) f[k] += o[k];
      }
      for (int k = 0; k < n; ++k) f[k] = power_factor(P.weight, P.power, f[k]);
      for (int t = 0; t < T; ++t) {
        float* o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
        for (int k = 0; k < n; ++k) o[k] = o[k] * f[k];
      }
    } else {
      for (int t = 0; t < T; ++t) {
        float* o = out + static_cast<std::ptrdiff_t>(t) * stride + l0;
        for (int k = 0; k < n; ++k) o[k] = o[k] * P.weight;
      }
    }
  }
}

}  // namespace mppi::plugins
