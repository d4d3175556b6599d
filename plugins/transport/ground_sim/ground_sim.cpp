// The `ground_sim` transport; see ground_sim.hpp.
#include "ground_sim.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "mppi/ground_world/world2d.hpp"

namespace mppi {
namespace gsim {

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kOdomTag = 0x4F444F4Du;  // "ODOM"
constexpr std::uint32_t kOdomTag2 = 0x4F444F32u;  // "ODO2"
constexpr std::uint32_t kFixTag = 0x4649584Cu;   // "FIXL"
constexpr std::uint32_t kFixTag2 = 0x46495832u;  // "FIX2"
constexpr std::uint64_t kTagPlant = 0x504C414E54ull;  // "PLANT"

/// splitmix64 of seed ^ tag: independent streams of one run seed.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t tag) {
  std::uint64_t z = seed ^ tag;
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

const char* model_name(int m) {
  switch (m) {
    case ground::kOmni: return "omni";
    case ground::kAckermann: return "ackermann";
    case ground::kWheels: return "diff_drive_wheels";
    default: return "diff_drive";
  }
}
}  // namespace

GroundSim::GroundSim() = default;

GroundSim::~GroundSim() { stop(); }

void GroundSim::on_declare_parameters(ParameterDeclarer& p) {
  p.add("model", &model_, std::string("auto"))
      .choices({"auto", "diff_drive", "omni", "ackermann", "diff_drive_wheels"})
      .describe("motion model of the true robot; auto: the one whose controls the dynamics plugin has "
                "(vx, wz: diff_drive; vx, vy, wz: omni; vx, steer or kappa: ackermann; wl, wr: diff_drive_wheels)");
  p.add("physics_dt", &physics_dt_, 0.005).range(1e-5, 0.1).unit("s").describe("integration step of the plant");
  p.add("vx_max", &vx_max_, 0.5).range(-100.0, 100.0).unit("m/s").describe("plant: largest forward speed");
  p.add("vx_min", &vx_min_, -0.35).range(-100.0, 100.0).unit("m/s").describe("plant: smallest (reverse) speed");
  p.add("vy_max", &vy_max_, 0.5).at_least(0.0).unit("m/s").describe("plant (omni): |vy| bound");
  p.add("wz_max", &wz_max_, 1.9).at_least(0.0).unit("rad/s").describe("plant (diff_drive, omni): |wz| bound");
  p.add("steering", &steering_, std::string("angle")).choices({"angle", "curvature"})
      .describe("plant (ackermann): the second control is the steering angle or the curvature");
  p.add("wheelbase", &wheelbase_, 0.5).range(1e-3, 100.0).unit("m").describe("plant (ackermann): axle distance");
  p.add("min_turning_radius", &min_turning_radius_, 0.2).range(1e-3, 1e4).unit("m")
      .describe("plant (ackermann): tightest turn");
  p.add("wheel_radius", &wheel_radius_, 1.0).range(1e-4, 100.0).unit("m").describe("plant (wheels): r");
  p.add("track_width", &track_width_, 1.0).range(1e-4, 100.0).unit("m").describe("plant (wheels): L");
  p.add("wheel_speed_min", &wheel_speed_min_, -0.35).range(-1e4, 1e4).unit("rad/s").describe("plant (wheels)");
  p.add("wheel_speed_max", &wheel_speed_max_, 0.5).range(-1e4, 1e4).unit("rad/s").describe("plant (wheels)");
  p.add("acceleration_limits", &accel_on_, true).describe("plant: bound the accelerations (below)");
  p.add("ax_max", &ax_max_, 3.0).range(1e-3, 1e3).unit("m/s^2").describe("plant: forward acceleration bound");
  p.add("ax_min", &ax_min_, -3.0).range(-1e3, -1e-3).unit("m/s^2").describe("plant: deceleration bound (negative)");
  p.add("ay_max", &ay_max_, 3.0).range(1e-3, 1e3).unit("m/s^2").describe("plant (omni): lateral acceleration");
  p.add("ay_min", &ay_min_, -3.0).range(-1e3, -1e-3).unit("m/s^2").describe("plant (omni): lateral deceleration");
  p.add("az_max", &az_max_, 3.5).range(1e-3, 1e3).unit("rad/s^2").describe("plant: yaw acceleration bound");
  p.add("steering_rate_max", &steering_rate_max_, 1.0).range(1e-3, 1e3).unit("rad/s or 1/(m s)")
      .describe("plant (ackermann): steering rate bound");
  p.add("wheel_accel_max", &wheel_accel_max_, 1.0).range(1e-3, 1e4).unit("rad/s^2").describe("plant (wheels)");
  p.add("actuator_time_constant", &tau_, 0.0).range(0.0, 60.0).unit("s")
      .describe("plant: first-order lag of the reached velocities (0: none)");
  p.add("delay_mode", &delay_mode_, std::string("measured")).choices({"measured", "fixed"})
      .describe("apply each command after its measured computation time or after `delay`");
  p.add("delay", &delay_, 0.0).range(0.0, 5.0).unit("s").describe("fixed command delay (delay_mode: fixed)");
  p.add("slip_longitudinal", &slip_.longitudinal, 0.0).range(0.0, 0.95)
      .describe("mean fraction of the wheels' forward speed and yaw rate lost to slip");
  p.add("slip_lateral", &slip_.lateral, 0.0).range(0.0, 10.0).unit("s")
      .describe("side slip speed per centripetal acceleration (v w)");
  p.add("slip_noise", &slip_.noise, 0.0).range(0.0, 1.0)
      .describe("standard deviation of the longitudinal slip fraction, drawn per physics step from the seed");
  p.add("slip_lateral_noise", &slip_.lateral_noise, 0.0).range(0.0, 10.0).unit("m/s")
      .describe("standard deviation of a lateral slip speed, drawn per physics step from the seed");
  p.add("estimator", &estimator_mode_, std::string("truth")).choices({"truth", "odometry"})
      .describe("truth: the controller gets the true state; odometry: dead reckoning of noisy wheel odometry "
                "(blind to slip) corrected by a noisy pose fix at localization_rate");
  p.add("odometry_noise", &odom_noise_, std::vector<double>{0.0, 0.0}).size(2)
      .describe("standard deviations of the odometry's speeds per physics step [m/s, rad/s]");
  p.add("localization_rate", &loc_rate_, 10.0).at_least(0.0).unit("Hz")
      .describe("estimator odometry: rate of the absolute pose fixes (0: pure dead reckoning)");
  p.add("localization_noise", &loc_noise_, std::vector<double>{0.0, 0.0}).size(2)
      .describe("standard deviations of a pose fix [m (x and y), rad]");
  p.add("localization_gain", &loc_gain_, 0.2).range(0.0, 1.0)
      .describe("fraction of the fix's error the estimate corrects per fix");
  p.add("radius", &radius_, 0.3).at_least(0.0).unit("m").describe("circular footprint radius (no `footprint`)");
  p.add("footprint", &footprint_, std::vector<double>{}).size_range(0, 2 * 64).unit("m")
      .describe("polygon footprint [x0, y0, x1, y1, ...] in the robot frame (x forward, y left), >= 3 points; "
                "empty: a disc of `radius`");
  p.add("collision_merge_time", &merge_time_, 0.1).at_least(0.0).unit("s")
      .describe("contacts closer in time than this count as one collision");
  p.add("end_on_collision", &end_on_collision_, true).describe("finish the run at the first collision");
  p.add("trajectory", &write_trajectory_, true)
      .describe("write trajectory.csv (and rollouts.csv when rollouts are recorded) in the output folder");
  p.add("rollout_period", &rollout_period_, 1.0).at_least(0.0).unit("s")
      .describe("time between rollout snapshots in rollouts.csv (controller.visualize_rollouts > 0; 0: every cycle)");
}

bool GroundSim::on_validate(std::string* error) const {
  if (vx_min_ > vx_max_) {
    *error = fmt::format("vx_min ({:g}) is above vx_max ({:g}); give vx_min <= vx_max", vx_min_, vx_max_);
    return false;
  }
  if (wheel_speed_min_ > wheel_speed_max_) {
    *error = fmt::format("wheel_speed_min ({:g}) is above wheel_speed_max ({:g})", wheel_speed_min_, wheel_speed_max_);
    return false;
  }
  if (!footprint_.empty()) {
    if (footprint_.size() % 2 != 0 || footprint_.size() < 6) {
      *error = fmt::format("footprint has {} values; give x, y pairs of at least 3 points [x0, y0, x1, y1, x2, y2]",
                           footprint_.size());
      return false;
    }
    std::vector<ground_world::Vec2> pts;
    for (std::size_t i = 0; i < footprint_.size(); i += 2) pts.push_back({footprint_[i], footprint_[i + 1]});
    ground_world::Footprint fp;
    std::string why;
    if (!ground_world::Footprint::polygon(pts, &fp, &why)) {
      *error = "footprint: " + why;
      return false;
    }
  }
  for (double v : odom_noise_)
    if (!(v >= 0.0)) {
      *error = "odometry_noise: standard deviations must be >= 0";
      return false;
    }
  for (double v : loc_noise_)
    if (!(v >= 0.0)) {
      *error = "localization_noise: standard deviations must be >= 0";
      return false;
    }
  return true;
}

void GroundSim::build_plant_params(ground::ModelParams* out) const {
  const float inf = kInf;
  ground::ModelParams P;
  P.model = plant_model_ == "omni" ? ground::kOmni
          : plant_model_ == "ackermann" ? ground::kAckermann
          : plant_model_ == "diff_drive_wheels" ? ground::kWheels : ground::kDiffDrive;
  P.channels = P.model == ground::kOmni ? 3 : 2;
  P.velocity_states = 1;
  P.steer_angle = plant_steering_ == "angle" ? 1 : 0;
  P.inv_wheelbase = static_cast<float>(1.0 / wheelbase_);
  P.half_radius = static_cast<float>(0.5 * wheel_radius_);
  P.radius_over_track = static_cast<float>(wheel_radius_ / track_width_);
  auto acc = [&](int j, double up, double down) {
    P.acc_up[j] = accel_on_ ? static_cast<float>(up) : inf;
    P.acc_down[j] = accel_on_ ? static_cast<float>(down) : inf;
  };
  auto box = [&](int j, double lo, double hi) {
    P.lo[j] = static_cast<float>(lo);
    P.hi[j] = static_cast<float>(hi);
  };
  switch (P.model) {
    case ground::kOmni:
      box(0, vx_min_, vx_max_); box(1, -vy_max_, vy_max_); box(2, -wz_max_, wz_max_);
      acc(0, ax_max_, -ax_min_); acc(1, ay_max_, -ay_min_); acc(2, az_max_, az_max_);
      break;
    case ground::kAckermann: {
      const double smax = P.steer_angle ? std::atan(wheelbase_ / min_turning_radius_) : 1.0 / min_turning_radius_;
      box(0, vx_min_, vx_max_); box(1, -smax, smax);
      acc(0, ax_max_, -ax_min_); acc(1, steering_rate_max_, steering_rate_max_);
      break;
    }
    case ground::kWheels:
      for (int j = 0; j < 2; ++j) { box(j, wheel_speed_min_, wheel_speed_max_); acc(j, wheel_accel_max_, wheel_accel_max_); }
      break;
    default:
      box(0, vx_min_, vx_max_); box(1, -wz_max_, wz_max_);
      acc(0, ax_max_, -ax_min_); acc(1, az_max_, az_max_);
      break;
  }
  *out = P;
}

void GroundSim::on_init(const InitContext& ctx) {
  dyn_ = ctx.dynamics;
  if (!dyn_) throw PluginError("ground_sim needs a dynamics plugin in the pipeline (for its state and command layouts)");
  nx_ = dyn_->nx();
  nu_ = dyn_->nu();
  geometry_ = ctx.geometry;
  planar_ = geometry_ ? geometry_->planar() : nullptr;
  world_ = ctx.world;
  mission_ = ctx.mission ? *ctx.mission : MissionSpec{};
  seed_ = ctx.seed;
  use_truth_ = estimator_mode_ == "truth";
  fixed_delay_ = delay_mode_ == "fixed";

  // The plant's model and the controller's controls, matched by name.
  std::vector<std::string> controls;
  for (const auto& e : dyn_->control_spec().elements) controls.push_back(e.name);
  auto has = [&](const char* n) { return std::find(controls.begin(), controls.end(), n) != controls.end(); };
  plant_model_ = model_;
  plant_steering_ = steering_;
  if (model_ == "auto") {
    if (has("wl") && has("wr")) plant_model_ = "diff_drive_wheels";
    else if (has("vx") && (has("steer") || has("kappa"))) {
      plant_model_ = "ackermann";
      plant_steering_ = has("steer") ? "angle" : "curvature";
    } else if (has("vx") && has("vy") && has("wz")) plant_model_ = "omni";
    else if (has("vx") && has("wz")) plant_model_ = "diff_drive";
    else
      throw PluginError(fmt::format("model auto: the dynamics '{}' has controls [{}], none of a ground model "
                                    "(vx, wz | vx, vy, wz | vx, steer | vx, kappa | wl, wr); set `model`",
                                    dyn_->instance_name(), fmt::join(controls, ", ")));
  }
  ground::ModelParams P;
  build_plant_params(&P);
  switch (P.model) {
    case ground::kOmni: channel_names_ = {"vx", "vy", "wz"}; break;
    case ground::kAckermann: channel_names_ = {"vx", P.steer_angle ? "steer" : "kappa"}; break;
    case ground::kWheels: channel_names_ = {"wl", "wr"}; break;
    default: channel_names_ = {"vx", "wz"}; break;
  }
  channel_of_ = {-1, -1, -1};
  for (std::size_t i = 0; i < controls.size(); ++i) {
    const auto it = std::find(channel_names_.begin(), channel_names_.end(), controls[i]);
    if (it == channel_names_.end())
      throw PluginError(fmt::format("the dynamics' control '{}' is not a command of the {} plant (channels [{}]); "
                                    "set `model` to the robot the controller drives",
                                    controls[i], model_name(P.model), fmt::join(channel_names_, ", ")));
    channel_of_[static_cast<std::size_t>(it - channel_names_.begin())] = static_cast<int>(i);
  }
  plant_.configure(P, tau_, slip_, derive_seed(seed_, kTagPlant));
  {
    std::vector<float> xs(static_cast<std::size_t>(std::max(nx_, 1)));
    OdometryData od;
    std::string why;
    if (!dyn_->state_from_odometry(od, xs.data(), &why))
      throw PluginError(fmt::format("dynamics '{}' cannot build its state from odometry ({}); ground_sim delivers odometry",
                                    dyn_->instance_name(), why));
  }
  if (!planar_ && !geometry_ && !world_ && logger())
    logger()->warn(fmt::format("{}: no world: collisions are not checked", ctx.instance));
  if (!planar_ && !footprint_.empty() && logger())
    logger()->warn(fmt::format("{}: the world has no planar queries; the polygon footprint is checked as its "
                               "circumscribed disc", ctx.instance));

  plant_.reset(mission_.start_position[0], mission_.start_position[1], wrap(mission_.start_yaw));
  est_ = EstimateState{};
  est_.x = plant_.state().x;
  est_.y = plant_.state().y;
  est_.theta = plant_.state().theta;
  x_est_.assign(static_cast<std::size_t>(nx_), 0.f);
  x_true_.assign(static_cast<std::size_t>(nx_), 0.f);
  last_cmd_.assign(static_cast<std::size_t>(nu_), 0.f);
  u_applied_ = {0, 0, 0};
  progress_ = MissionProgress(mission_);
  steps_ = 0;
  t_ = 0.0;
  next_fix_ = loc_rate_ > 0.0 ? 1.0 / loc_rate_ : std::numeric_limits<double>::infinity();
  prev_x_ = plant_.state().x;
  prev_y_ = plant_.state().y;
  {
    const Pose pose = Pose::from_yaw({prev_x_, prev_y_, 0.0}, plant_.state().theta);
    progress_.add(pose);
  }
  min_clearance_ = clearance(plant_.state().x, plant_.state().y, plant_.state().theta);
  update_outputs();
  fresh_ = true;

  if (write_trajectory_ && !ctx.output_dir.empty()) {
    std::string why;
    if (geometry_ && !write_primitives(*geometry_, ctx.output_dir + "/world_primitives.txt", &why))
      throw PluginError(why + "; check the output folder");
    const std::string path = ctx.output_dir + "/trajectory.csv";
    file_ = std::fopen(path.c_str(), "w");
    if (!file_) throw PluginError(fmt::format("cannot write {}: {}; check the output folder", path, std::strerror(errno)));
    buffer_.resize(1 << 16);
    std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
    std::string h = "t";
    for (const auto& e : dyn_->state_spec().elements) h += ",true_" + e.name;
    for (const auto& e : dyn_->state_spec().elements) h += ",est_" + e.name;
    for (const auto& e : dyn_->control_spec().elements) h += ",cmd_" + e.name;
    h += ",x,y,theta,vx,vy,wz,speed,clearance,cost,iteration_ms,goal_index,failsafe\n";
    std::fputs(h.c_str(), file_);
    const std::string rpath = ctx.output_dir + "/rollouts.csv";
    rollouts_ = std::fopen(rpath.c_str(), "w");
    if (!rollouts_) throw PluginError(fmt::format("cannot write {}: {}", rpath, std::strerror(errno)));
    rollout_buffer_.resize(1 << 16);
    std::setvbuf(rollouts_, rollout_buffer_.data(), _IOFBF, rollout_buffer_.size());
    std::fputs("t,rollout,step,x,y\n", rollouts_);
  }
}

double GroundSim::clearance(double x, double y, double yaw) const {
  const int n = static_cast<int>(footprint_.size() / 2);
  if (planar_) return planar_->footprint_clearance(x, y, yaw, footprint_.data(), n, radius_);
  double r = radius_;
  if (n > 0) {
    r = 0.0;
    for (int i = 0; i < n; ++i) r = std::max(r, std::hypot(footprint_[2 * i], footprint_[2 * i + 1]));
  }
  if (geometry_) {
    const double p[3] = {x, y, 0.0};
    return geometry_->distance(p) - r;
  }
  if (world_) {
    // No exact geometry: the disc's centre and eight points of its rim.
    for (int k = 0; k <= 8; ++k) {
      const double a = k * M_PI / 4.0, rr = k == 8 ? 0.0 : r;
      int ix, iy, iz;
      if (world_->world_to_index(x + rr * std::cos(a), y + rr * std::sin(a), 0.5 * world_->geometry().resolution[2],
                                 &ix, &iy, &iz) &&
          world_->at(ix, iy, iz) == Cell::kOccupied)
        return 0.0;
    }
  }
  return std::numeric_limits<double>::infinity();
}

void GroundSim::estimator_step(double dt) {
  const PlantState& s = plant_.state();
  if (use_truth_) {
    est_ = EstimateState{s.x, s.y, s.theta, s.vx, s.vy, s.wz};
    return;
  }
  // Wheel odometry: the velocities the wheels give (no slip), plus noise.
  double v = 0.0, vy = 0.0, w = 0.0;
  {
    float dx, dy, dth;
    pose_rates(plant_.params(), 0.f, s.v.data(), &dx, &dy, &dth);
    v = dx;  // heading 0: the rates are the body twist
    vy = dy;
    w = dth;
  }
  if (odom_noise_[0] > 0.0 || odom_noise_[1] > 0.0) {
    double z0, z1, z2, z3;
    normals2(seed_, static_cast<std::uint64_t>(steps_), kOdomTag, &z0, &z1);
    normals2(seed_, static_cast<std::uint64_t>(steps_), kOdomTag2, &z2, &z3);
    v += odom_noise_[0] * z0;
    if (plant_.params().model == ground::kOmni) vy += odom_noise_[0] * z2;
    w += odom_noise_[1] * z1;
  }
  const double c = std::cos(est_.theta), sn = std::sin(est_.theta);
  est_.x += dt * (c * v - sn * vy);
  est_.y += dt * (sn * v + c * vy);
  est_.theta = wrap(est_.theta + dt * w);
  est_.vx = v;
  est_.vy = vy;
  est_.wz = w;
  if (t_ + 1e-9 >= next_fix_) {
    double z0, z1, z2, z3;
    normals2(seed_, fixes_, kFixTag, &z0, &z1);
    normals2(seed_, fixes_, kFixTag2, &z2, &z3);
    const double fx = s.x + loc_noise_[0] * z0, fy = s.y + loc_noise_[0] * z1, fth = s.theta + loc_noise_[1] * z2;
    est_.x += loc_gain_ * (fx - est_.x);
    est_.y += loc_gain_ * (fy - est_.y);
    est_.theta = wrap(est_.theta + loc_gain_ * wrap(fth - est_.theta));
    ++fixes_;
    next_fix_ = static_cast<double>(fixes_ + 1) / loc_rate_;
  }
}

void GroundSim::apply_due() {
  while (q_size_ > 0 && queue_[static_cast<std::size_t>(q_head_)].time <= t_ + 1e-9) {
    u_applied_ = queue_[static_cast<std::size_t>(q_head_)].u;
    q_head_ = (q_head_ + 1) % kQueue;
    --q_size_;
  }
}

namespace {
/// Body speed below which a backwards motion does not count as reversing (reverse_time_share) [m/s].
constexpr double kReverseSpeed = 0.02;
}  // namespace

void GroundSim::physics_step() {
  const double dt = physics_dt_;
  apply_due();
  ++steps_;
  if (done_) {  // the run is over: the robot stays where it ended, the metrics are frozen
    t_ = static_cast<double>(steps_) * dt;
    return;
  }
  plant_.step(dt, u_applied_.data());
  t_ = static_cast<double>(steps_) * dt;
  estimator_step(dt);
  const PlantState& s = plant_.state();
  if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.theta)) {
    done_ = true;
    done_reason_ = "error: the simulated state diverged (NaN)";
    end_time_ = t_;
    return;
  }
  const double moved = std::hypot(s.x - prev_x_, s.y - prev_y_);
  distance_ += moved;
  if (s.vx < 0.0) reverse_distance_ += moved;
  if (s.vx < -kReverseSpeed) reverse_time_ += dt;
  prev_x_ = s.x;
  prev_y_ = s.y;
  const double speed = std::hypot(s.vx, s.vy);
  max_speed_ = std::max(max_speed_, speed);
  speed_time_ += speed * dt;
  const double ex = est_.x - s.x, ey = est_.y - s.y;
  est_err_sq_ += ex * ex + ey * ey;
  ++est_err_n_;
  progress_.add(Pose::from_yaw({s.x, s.y, 0.0}, s.theta));
  const double clr = clearance(s.x, s.y, s.theta);
  min_clearance_ = std::min(min_clearance_, clr);
  if (clr <= 0.0) {
    if (t_ - last_contact_t_ > merge_time_) ++n_collisions_;
    last_contact_t_ = t_;
  }
  if (n_collisions_ > 0 && end_on_collision_) {
    done_ = true;
    done_reason_ = "collision";
  } else if (progress_.all_reached() && !mission_.goals.empty()) {
    done_ = true;
    success_ = true;
    done_reason_ = "mission complete";
  } else if (mission_.timeout > 0.0 && t_ >= mission_.timeout - 1e-9) {
    done_ = true;
    done_reason_ = "mission timeout";
  }
  if (done_) end_time_ = t_;
}

void GroundSim::advance_to(double t) {
  const bool was_done = done_;
  while (static_cast<double>(steps_ + 1) * physics_dt_ <= t + 0.5 * physics_dt_) physics_step();
  apply_due();
  // Jerk at the control rate from the true world-frame velocity (the last
  // interval counts up to the end of the run).
  const PlantState& s = plant_.state();
  const double end = done_ ? end_time_ : t_;
  const double h = end - prev_report_t_;
  if (h > 1e-9 && !was_done) {
    const double c = std::cos(s.theta), sn = std::sin(s.theta);
    const double v[2] = {c * s.vx - sn * s.vy, sn * s.vx + c * s.vy};
    const double a[2] = {(v[0] - prev_v_[0]) / h, (v[1] - prev_v_[1]) / h};
    if (jerk_samples_ >= 1) {
      const double jx = (a[0] - prev_a_[0]) / h, jy = (a[1] - prev_a_[1]) / h;
      if (jerk_samples_ >= 2) {
        jerk_sq_ += (jx * jx + jy * jy) * h;
        jerk_time_ += h;
      }
    }
    prev_v_[0] = v[0]; prev_v_[1] = v[1];
    prev_a_[0] = a[0]; prev_a_[1] = a[1];
    ++jerk_samples_;
    if (wz_samples_ >= 1) {
      const double dw = (s.wz - prev_wz_) / h;
      yaw_acc_sq_ += dw * dw * h;
      yaw_acc_time_ += h;
    }
    prev_wz_ = s.wz;
    ++wz_samples_;
    prev_report_t_ = end;
  }
  update_outputs();
  fresh_ = true;
}

void GroundSim::update_outputs() {
  const PlantState& s = plant_.state();
  auto fill = [&](double x, double y, double th, double vx, double vy, double wz, float* out) {
    odom_.stamp = Stamp::from_seconds(t_);
    odom_.position = {x, y, 0.0};
    odom_.orientation = {0.0, 0.0, std::sin(0.5 * th), std::cos(0.5 * th)};
    odom_.linear_velocity = {vx, vy, 0.0};
    odom_.angular_velocity = {0.0, 0.0, wz};
    return dyn_->state_from_odometry(odom_, out, &conv_error_);
  };
  // The truth in the dynamics' layout: the wheels' reached velocities as its velocities.
  float dx, dy, dth;
  pose_rates(plant_.params(), 0.f, s.v.data(), &dx, &dy, &dth);
  if (!fill(s.x, s.y, s.theta, dx, dy, dth, x_true_.data())) ++rejected_states_;
  if (!fill(est_.x, est_.y, est_.theta, est_.vx, est_.vy, est_.wz, x_est_.data())) ++rejected_states_;
}

StateSample GroundSim::latest_state() {
  StateSample s;
  s.time = t_;
  s.x = x_est_.data();
  s.fresh = fresh_;
  fresh_ = false;
  return s;
}

void GroundSim::send_command(const CommandOut& cmd) {
  if (!cmd.u) return;
  const double d = fixed_delay_ ? delay_ : std::max(0.0, cmd.computation_time);
  Pending p;
  p.time = std::max(t_, cmd.time + d);
  p.u = {0.f, 0.f, 0.f};
  for (std::size_t j = 0; j < channel_names_.size(); ++j)
    if (channel_of_[j] >= 0) p.u[j] = cmd.u[channel_of_[j]];
  std::copy(cmd.u, cmd.u + nu_, last_cmd_.begin());
  if (q_size_ == kQueue) {  // full: the oldest takes effect now
    u_applied_ = queue_[static_cast<std::size_t>(q_head_)].u;
    q_head_ = (q_head_ + 1) % kQueue;
    --q_size_;
  }
  queue_[static_cast<std::size_t>((q_head_ + q_size_) % kQueue)] = p;
  ++q_size_;
}

void GroundSim::report(const IterationReport& r) {
  const PlantState& s = plant_.state();
  if (!done_ && r.reference && r.reference->path && r.reference->path_size >= 2) {
    // The true position's distance to the reference path (its polyline).
    const Pose* q = r.reference->path;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i + 1 < r.reference->path_size; ++i) {
      const double ax = q[i].position[0], ay = q[i].position[1];
      const double bx = q[i + 1].position[0] - ax, by = q[i + 1].position[1] - ay;
      const double l2 = bx * bx + by * by;
      const double f = l2 > 0.0 ? std::clamp(((s.x - ax) * bx + (s.y - ay) * by) / l2, 0.0, 1.0) : 0.0;
      best = std::min(best, std::hypot(s.x - ax - f * bx, s.y - ay - f * by));
    }
    path_err_sq_ += best * best;
    path_err_max_ = std::max(path_err_max_, best);
    ++path_err_n_;
  }
  if (!file_) return;
  std::fprintf(file_, "%.6f", t_);
  for (float v : x_true_) std::fprintf(file_, ",%.9g", static_cast<double>(v));
  for (float v : x_est_) std::fprintf(file_, ",%.9g", static_cast<double>(v));
  for (float v : last_cmd_) std::fprintf(file_, ",%.9g", static_cast<double>(v));
  const double clr = clearance(s.x, s.y, s.theta);
  std::fprintf(file_, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6f,%d,%d\n", s.x, s.y, s.theta, s.vx, s.vy,
               s.wz, std::hypot(s.vx, s.vy), std::isfinite(clr) ? clr : -1.0, r.min_cost, r.iteration_ms,
               r.reference ? r.reference->goal_index : 0, r.failsafe_state);
  if (rollouts_ && r.rollout_states && r.rollout_count > 0 && r.nx >= 2 && t_ + 1e-9 >= next_rollout_t_) {
    const int steps = r.horizon + 1;
    for (int k = 0; k < r.rollout_count; ++k)
      for (int i = 0; i < steps; ++i) {
        const float* x = r.rollout_states + (static_cast<std::size_t>(k) * steps + i) * r.nx;
        std::fprintf(rollouts_, "%.6f,%d,%d,%.6g,%.6g\n", t_, k, i, static_cast<double>(x[0]),
                     static_cast<double>(x[1]));
      }
    ++rollout_snapshots_;
    next_rollout_t_ = t_ + rollout_period_;
  }
}

bool GroundSim::finished(std::string* reason) const {
  if (!done_) return false;
  if (reason) *reason = "ground_sim: " + done_reason_;
  return true;
}

void GroundSim::flush() {
  if (file_) std::fflush(file_);
  if (rollouts_) std::fflush(rollouts_);
}

void GroundSim::stop() {
  flush();
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (rollouts_) {
    std::fclose(rollouts_);
    rollouts_ = nullptr;
  }
}

std::vector<Metric> GroundSim::metrics() const {
  const double T = done_ ? end_time_ : t_;
  return {{"success", success_ ? 1.0 : 0.0},
          {"n_collisions", static_cast<double>(n_collisions_)},
          {"time_s", T},
          {"path_length_m", distance_},
          {"mean_speed_mps", T > 0.0 ? speed_time_ / T : 0.0},
          {"max_speed_mps", max_speed_},
          {"min_clearance_m", min_clearance_},
          {"jerk_rms_mps3", jerk_time_ > 0.0 ? std::sqrt(jerk_sq_ / jerk_time_) : 0.0},
          {"goals_reached", static_cast<double>(progress_.goals_reached())},
          {"completion_percent", progress_.percent()},
          {"estimate_error_rms_m", est_err_n_ > 0 ? std::sqrt(est_err_sq_ / static_cast<double>(est_err_n_)) : 0.0},
          {"rejected_sim_states", static_cast<double>(rejected_states_)},
          {"rollout_snapshots", static_cast<double>(rollout_snapshots_)},
          {"reverse_distance_m", reverse_distance_},
          {"reverse_time_share", T > 0.0 ? reverse_time_ / T : 0.0},
          {"yaw_accel_rms_radps2", yaw_acc_time_ > 0.0 ? std::sqrt(yaw_acc_sq_ / yaw_acc_time_) : 0.0},
          {"path_error_rms_m", path_err_n_ > 0 ? std::sqrt(path_err_sq_ / static_cast<double>(path_err_n_)) : 0.0},
          {"path_error_max_m", path_err_max_}};
}

}  // namespace gsim
}  // namespace mppi
