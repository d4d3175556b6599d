// The `simulator` transport; see simulator.hpp.
#include "simulator.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>

namespace mppi {
namespace sim {

namespace {
constexpr std::uint64_t kTagModelError = 1, kTagWind = 2, kTagSensors = 3;

bool finite3(const double* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}
}  // namespace

Simulator::Simulator() = default;

Simulator::~Simulator() {
  if (file_) {
    flush_rows();
    std::fclose(file_);
    file_ = nullptr;
  }
}

void Simulator::on_declare_parameters(ParameterDeclarer& p) {
  p.add("physics_dt", &physics_dt_, 0.002).range(1e-5, 0.1).unit("s")
      .describe("integration step of the true plant (RK4); 0.002 s = 500 Hz as in RotorS");
  // nominal vehicle (the model's defaults); model_error perturbs mass and inertia
  p.add("mass", &mass_, 0.716).positive().unit("kg").describe("nominal vehicle mass (before model error)");
  p.add("inertia", &inertia_, std::vector<double>{0.007, 0.007, 0.012}).size(3).positive()
      .unit("kg m^2").describe("nominal inertia diagonal [Jxx, Jyy, Jzz] (before model error)");
  p.add("arm_length", &arm_length_, 0.17).positive().unit("m").describe("centre to rotor axis");
  p.add("kF", &kF_, 8.54858e-6).positive().unit("N/(rad/s)^2").describe("rotor thrust constant F_i = kF w_i^2");
  p.add("kM", &kM_, 0.016).positive().unit("m").describe("rotor moment constant M_i = kM F_i");
  p.add("min_rotor_speed", &min_rotor_speed_, 0.0).at_least(0.0).unit("rad/s").describe("rotor speed lower limit");
  p.add("max_rotor_speed", &max_rotor_speed_, 838.0).positive().unit("rad/s").describe("rotor speed upper limit");
  p.add("gravity", &gravity_, 9.81).positive().unit("m/s^2").describe("gravitational acceleration");
  p.add("tau_up", &tau_up_, 0.0125).at_least(0.0).unit("s").describe("motor time constant while speeding up");
  p.add("tau_down", &tau_down_, 0.025).at_least(0.0).unit("s").describe("motor time constant while slowing down");
  p.add("rotor_drag", &rotor_drag_, 8.06428e-5).at_least(0.0).unit("N s/(m rad)")
      .describe("rotor drag per rotor: -|w| c v_perp (0 disables)");
  p.add("model_error", &model_error_, 0.10).range(0.0, 0.9)
      .describe("plant mass and inertia = nominal * U(1 - e, 1 + e), drawn per trial from the seed");
  p.add("mass_factor", &mass_factor_param_, 0.0).range(0.0, 10.0)
      .describe("if > 0: use this plant/nominal mass factor instead of drawing one");
  p.add("inertia_factor", &inertia_factor_param_, 0.0).range(0.0, 10.0)
      .describe("if > 0: use this plant/nominal inertia factor instead of drawing one");
  // wind
  p.add("wind", &wind_, true).describe("wind force on (BOARR's noisy mode, as in the paper)");
  p.add("wind_mean", &wind_mean_, std::vector<double>{1.0, 0.0, 0.0}).size(3).unit("N")
      .describe("mean wind force (world frame); its magnitude is redrawn every physics step");
  p.add("wind_variance", &wind_variance_, 0.5).at_least(0.0).unit("N^2")
      .describe("variance of the wind force magnitude along wind_mean");
  p.add("gust_mean", &gust_mean_, std::vector<double>{0.0, 1.0, 0.0}).size(3).unit("N")
      .describe("mean gust force (world frame), blowing during the last gust_duration of each gust_period");
  p.add("gust_variance", &gust_variance_, 0.5).at_least(0.0).unit("N^2").describe("variance of the gust magnitude");
  p.add("gust_period", &gust_period_, 20.0).at_least(0.0).unit("s").describe("gust cycle length (0: no gust)");
  p.add("gust_duration", &gust_duration_, 5.0).at_least(0.0).unit("s").describe("gust length at the end of each cycle");
  // sensors and estimator
  p.add("noise", &noise_, true).describe("sensor noise and IMU biases on");
  p.add("estimator", &estimator_mode_, std::string("filter")).choices({"filter", "ekf", "truth"})
      .describe("'filter' (alias 'ekf'): complementary attitude filter + per-axis position/velocity "
                "Kalman filter on IMU, GPS and attitude measurements; 'truth': the true state");
  p.add("gps_rate", &sensor_.gps_rate, 10.0).positive().unit("Hz").describe("GPS position/velocity rate");
  p.add("gps_position_noise", &sensor_.gps_position_noise, 0.05).at_least(0.0).unit("m").describe("GPS position sigma");
  p.add("gps_velocity_noise", &sensor_.gps_velocity_noise, 0.05).at_least(0.0).unit("m/s").describe("GPS velocity sigma");
  p.add("attitude_rate", &sensor_.attitude_rate, 50.0).positive().unit("Hz")
      .describe("attitude measurement rate (magnetometer + tilt, or an attitude sensor)");
  p.add("attitude_noise", &sensor_.attitude_noise, 0.01).at_least(0.0).unit("rad").describe("attitude sigma per axis");
  p.add("gyro_noise_density", &sensor_.gyro_noise_density, 3.394e-4).at_least(0.0).unit("rad/s/sqrt(Hz)")
      .describe("gyro white noise (ADIS16448)");
  p.add("gyro_bias_walk", &sensor_.gyro_bias_walk, 3.8785e-5).at_least(0.0).unit("rad/s^2/sqrt(Hz)")
      .describe("gyro bias random walk");
  p.add("accel_noise_density", &sensor_.accel_noise_density, 0.004).at_least(0.0).unit("m/s^2/sqrt(Hz)")
      .describe("accelerometer white noise");
  p.add("accel_bias_walk", &sensor_.accel_bias_walk, 0.006).at_least(0.0).unit("m/s^3/sqrt(Hz)")
      .describe("accelerometer bias random walk");
  p.add("attitude_gain", &est_params_.k_att, 0.05).range(0.0, 1.0)
      .describe("complementary filter: fraction of the attitude error corrected per measurement");
  p.add("gyro_bias_gain", &est_params_.k_bias, 0.002).range(0.0, 1.0)
      .describe("complementary filter: gyro bias integral gain per measurement");
  p.add("accel_process_noise", &est_params_.accel_process_noise, 0.2).positive().unit("m/s^2/sqrt(Hz)")
      .describe("Kalman filter acceleration noise density (IMU noise plus attitude error)");
  // command delay
  p.add("delay_mode", &delay_mode_, std::string("measured")).choices({"measured", "fixed"})
      .describe("apply each command after its measured computation time or after `delay`");
  p.add("delay", &delay_, 0.0).range(0.0, 1.0).unit("s").describe("fixed command delay (delay_mode: fixed)");
  // collisions and ground
  p.add("radius", &radius_, 0.27).positive().unit("m").describe("collision sphere (rotor tips: 0.17 + 0.10 m)");
  p.add("ground_height", &ground_height_, 0.0).unit("m").describe("z of the ground plane");
  p.add("rest_height", &rest_height_, 0.05).at_least(0.0).unit("m")
      .describe("height of the centre above the ground when standing on it (landing gear)");
  p.add("touchdown_speed", &touchdown_speed_, 2.0).positive().unit("m/s")
      .describe("a touchdown in the landing leg faster than this is a collision");
  p.add("collision_merge_time", &merge_time_, 0.1).at_least(0.0).unit("s")
      .describe("contacts closer in time than this count as one collision (BOARR: 0.1 s)");
  p.add("end_on_collision", &end_on_collision_, true).describe("finish the trial at the first collision");
  p.add("trajectory", &write_trajectory_, true).describe("write trajectory.csv in the output folder");
  p.add("flush_rows", &flush_every_, 250).range(1, 100000).describe("rows buffered between trajectory flushes");
}

bool Simulator::on_validate(std::string* error) const {
  if (!(min_rotor_speed_ < max_rotor_speed_)) {
    *error = "min_rotor_speed must be below max_rotor_speed";
    return false;
  }
  const double hover = std::sqrt(mass_ * (1.0 + model_error_) * gravity_ / (4.0 * kF_));
  if (hover >= max_rotor_speed_) {
    *error = "the vehicle cannot hover: hover rotor speed " + std::to_string(hover) +
             " rad/s (with model_error) >= max_rotor_speed; lower mass or model_error or raise max_rotor_speed";
    return false;
  }
  if (gust_duration_ > gust_period_) {
    *error = "gust_duration (" + std::to_string(gust_duration_) + " s) exceeds gust_period (" +
             std::to_string(gust_period_) + " s)";
    return false;
  }
  return true;
}

void Simulator::on_init(const InitContext& ctx) {
  dyn_ = ctx.dynamics;
  if (dyn_ == nullptr) throw PluginError("no dynamics plugin in the pipeline; the simulator needs one for its conversions");
  nx_ = dyn_->nx();
  nu_ = dyn_->nu();
  geometry_ = ctx.geometry;
  world_ = ctx.world;
  mission_ = ctx.mission ? *ctx.mission : MissionSpec{};
  // The end of the mission as the reference provider declares it (goal_sequence:
  // a landing leg after the last goal, complete when landed and slow).
  auto ext = [&](const char* name, double fallback) {
    const int i = ctx.reference_extension(name);
    return (i >= 0 && ctx.reference) ? static_cast<double>(ctx.reference->extension[static_cast<std::size_t>(i)])
                                     : fallback;
  };
  land_ = ext("land_at_end", 0.0) != 0.0;
  landing_height_ = ext("landing_height", 0.0);
  landed_tolerance_ = ext("landed_tolerance", 0.15);
  landed_speed_ = ext("landed_speed", 0.3);
  landing_index_ = ctx.reference_extension("landing");
  seed_ = ctx.seed;
  use_truth_ = estimator_mode_ == "truth";
  fixed_delay_ = delay_mode_ == "fixed";

  // The dynamics must turn its commands into four rotor speeds and odometry into states.
  {
    std::vector<float> u0(static_cast<std::size_t>(std::max(nu_, 1)), 0.f);
    dyn_->nominal_control(u0.data());
    std::string why;
    if (!dyn_->command_to_actuators(u0.data(), &actuators_, &why) || actuators_.velocity.size() != 4) {
      throw PluginError("dynamics '" + dyn_->instance_name() +
                        "' does not convert its command to 4 rotor speeds (" + why +
                        "); the quadrotor simulator needs a rotor-speed command, use transport model_sim for other models");
    }
    std::vector<float> xs(static_cast<std::size_t>(std::max(nx_, 1)));
    OdometryData od;
    if (!dyn_->state_from_odometry(od, xs.data(), &why)) {
      throw PluginError("dynamics '" + dyn_->instance_name() + "' cannot build its state from odometry (" +
                        why + "); the simulator delivers odometry");
    }
  }

  // Model error: plant = nominal * factor, drawn per trial.
  Rng me(derive_seed(seed_, kTagModelError));
  const double fm = me.uniform(1.0 - model_error_, 1.0 + model_error_);
  const double fj = me.uniform(1.0 - model_error_, 1.0 + model_error_);
  mass_factor_ = mass_factor_param_ > 0.0 ? mass_factor_param_ : fm;
  inertia_factor_ = inertia_factor_param_ > 0.0 ? inertia_factor_param_ : fj;

  PlantParams pp;
  pp.body.mass = mass_ * mass_factor_;
  pp.body.Jxx = inertia_[0] * inertia_factor_;
  pp.body.Jyy = inertia_[1] * inertia_factor_;
  pp.body.Jzz = inertia_[2] * inertia_factor_;
  pp.body.arm_length = arm_length_;
  pp.body.kF = kF_;
  pp.body.kM = kM_;
  pp.body.min_rotor_speed = min_rotor_speed_;
  pp.body.max_rotor_speed = max_rotor_speed_;
  pp.body.gravity = gravity_;
  pp.tau_up = tau_up_;
  pp.tau_down = tau_down_;
  pp.rotor_drag = rotor_drag_;
  pp.ground_height = ground_height_;
  pp.rest_height = rest_height_;
  plant_.configure(pp);

  WindParams wp;
  wp.enabled = wind_;
  std::copy(wind_mean_.begin(), wind_mean_.end(), wp.mean.begin());
  wp.variance = wind_variance_;
  std::copy(gust_mean_.begin(), gust_mean_.end(), wp.gust_mean.begin());
  wp.gust_variance = gust_variance_;
  wp.gust_period = gust_period_;
  wp.gust_duration = gust_duration_;
  wind_model_.configure(wp, derive_seed(seed_, kTagWind));

  sensor_.noise = noise_;
  est_params_.gravity = gravity_;
  estimator_.configure(sensor_, est_params_, derive_seed(seed_, kTagSensors));

  x_est_.assign(static_cast<std::size_t>(nx_), 0.f);
  x_true_.assign(static_cast<std::size_t>(nx_), 0.f);
  progress_ = MissionProgress(mission_);

  // Start: hovering at the mission's start pose.
  plant_.reset_hover(mission_.start_position.data(), mission_.start_yaw);
  estimator_.reset(plant_.x());
  for (int i = 0; i < 4; ++i) w_cmd_[static_cast<std::size_t>(i)] = plant_.w()[i];
  steps_ = 0;
  t_ = 0.0;
  for (int i = 0; i < 3; ++i) prev_p_[static_cast<std::size_t>(i)] = plant_.x()[i];
  airborne_ = plant_.x()[quad::kZ] - ground_height_ >= radius_;
  progress_.add(prev_p_.data());
  update_outputs();

  // Trajectory file.
  ncols_ = 1 + 2 * nx_ + nu_ + 4 + 3 + 4;
  row_.assign(static_cast<std::size_t>(ncols_), 0.0);
  rows_.assign(static_cast<std::size_t>(ncols_) * static_cast<std::size_t>(flush_every_), 0.0);
  line_.assign(static_cast<std::size_t>(ncols_) * 32 + 16, '\0');
  if (write_trajectory_ && !ctx.output_dir.empty()) {
    const std::string path = ctx.output_dir + "/trajectory.csv";
    file_ = std::fopen(path.c_str(), "w");
    if (!file_) throw PluginError("cannot write " + path + ": " + std::strerror(errno) + "; check the output folder");
    std::string h = "t";
    const auto& xs = dyn_->state_spec().elements;
    const auto& us = dyn_->control_spec().elements;
    for (const auto& e : xs) h += ",true_" + e.name;
    for (const auto& e : xs) h += ",est_" + e.name;
    for (const auto& e : us) h += ",cmd_" + e.name;
    h += ",w1,w2,w3,w4,wind_fx,wind_fy,wind_fz,cost,iteration_ms,goal_index,failsafe\n";
    std::fputs(h.c_str(), file_);
    std::fflush(file_);
  }
}

void Simulator::start() {}

// ---- per physics step -----------------------------------------------------

bool Simulator::obstacle_contact(const double* p) const {
  if (geometry_) {
    const double d = geometry_->distance(p);
    if (!(d < radius_)) return false;
    const double hg = p[2] - ground_height_;
    if (d < hg - 1e-6) return true;  // something other than the ground is nearer
    // The ground is (one of) the nearest: look again from just above the
    // ground's reach, so that only obstacles count here.
    const double lifted[3] = {p[0], p[1], ground_height_ + radius_ + 1e-3};
    const double dl = geometry_->distance(lifted);
    return dl < radius_ && dl < (lifted[2] - ground_height_) - 1e-6;
  }
  if (world_) {
    // No exact geometry: the sphere's centre and its six extreme points.
    const double o[7][3] = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const auto& d : o) {
      const double q[3] = {p[0] + radius_ * d[0], p[1] + radius_ * d[1], p[2] + radius_ * d[2]};
      if (q[2] < ground_height_) continue;  // the ground is handled separately
      int ix, iy, iz;
      if (world_->world_to_index(q[0], q[1], q[2], &ix, &iy, &iz) && world_->at(ix, iy, iz) == Cell::kOccupied)
        return true;
    }
  }
  return false;
}

bool Simulator::contact(const double* p, double vz, bool landing) const {
  if (obstacle_contact(p)) return true;
  const double h = p[2] - ground_height_;
  if (h < radius_) {
    if (!landing) return true;
    // Landing leg: touching the ground is a landing unless it is a crash.
    if (h <= rest_height_ + 1e-9 && vz < -touchdown_speed_) return true;
  }
  return false;
}

void Simulator::register_contact(double t) {
  if (t - last_contact_t_ > merge_time_) ++n_collisions_;
  last_contact_t_ = t;
}

void Simulator::physics_step() {
  const double dt = physics_dt_;
  // Commands whose time has come.
  while (q_size_ > 0 && queue_[static_cast<std::size_t>(q_head_)].time <= t_ + 1e-9) {
    w_cmd_ = queue_[static_cast<std::size_t>(q_head_)].w;
    q_head_ = (q_head_ + 1) % kQueue;
    --q_size_;
  }
  wind_model_.sample(t_, wind_f_.data());
  const double vz_before = plant_.x()[quad::kVz];
  plant_.step(dt, w_cmd_.data(), wind_f_.data());
  ++steps_;
  t_ = static_cast<double>(steps_) * dt;
  if (!use_truth_) estimator_.step(t_, dt, plant_);

  if (done_) return;  // metrics are frozen at the end of the trial
  const double* x = plant_.x();
  const double p[3] = {x[quad::kX], x[quad::kY], x[quad::kZ]};
  if (!finite3(p)) {
    done_ = true;
    done_reason_ = "error: the simulated state diverged (NaN)";
    end_time_ = t_;
    return;
  }
  const double dx = p[0] - prev_p_[0], dy = p[1] - prev_p_[1], dz = p[2] - prev_p_[2];
  distance_ += std::sqrt(dx * dx + dy * dy + dz * dz);
  prev_p_ = {p[0], p[1], p[2]};
  energy_wh_ += dt * quad::total_power(plant_.w()) / 3600.0;
  const double sp = std::sqrt(x[quad::kVx] * x[quad::kVx] + x[quad::kVy] * x[quad::kVy] + x[quad::kVz] * x[quad::kVz]);
  max_speed_ = std::max(max_speed_, sp);
  for (int i = 0; i < 3; ++i) {
    wind_sum_[i] += wind_f_[static_cast<std::size_t>(i)];
    wind_sq_[i] += wind_f_[static_cast<std::size_t>(i)] * wind_f_[static_cast<std::size_t>(i)];
  }
  ++wind_n_;
  if (!use_truth_) {
    const auto& e = estimator_.estimate();
    const double ex = e.position[0] - p[0], ey = e.position[1] - p[1], ez = e.position[2] - p[2];
    est_err_sq_ += ex * ex + ey * ey + ez * ez;
    ++est_err_n_;
  }
  progress_.add(p);

  // Collisions. At touchdown use the vertical speed just before the ground stopped it.
  if (p[2] - ground_height_ >= radius_) airborne_ = true;
  const double vz = plant_.on_ground() ? std::min(vz_before, plant_.touchdown_speed()) : x[quad::kVz];
  const bool landing = landing_phase_ || !airborne_ || (land_ && progress_.all_reached());
  if (contact(p, vz, landing)) register_contact(t_);

  if (n_collisions_ > 0 && end_on_collision_) {
    done_ = true;
    done_reason_ = "collision";
  } else if (progress_.all_reached()) {
    bool landed = true;
    if (land_) {
      landed = std::fabs(p[2] - landing_height_) < landed_tolerance_ + rest_height_ && sp < landed_speed_;
    }
    if (landed) {
      done_ = true;
      mission_complete_ = true;
      done_reason_ = "mission complete";
    }
  }
  if (!done_ && mission_.timeout > 0.0 && t_ >= mission_.timeout) {
    done_ = true;
    done_reason_ = "mission timeout";
  }
  if (done_) end_time_ = t_;
}

void Simulator::advance_to(double t) {
  // Integer physics steps up to t (never past it by more than half a step).
  while (static_cast<double>(steps_ + 1) * physics_dt_ <= t + 0.5 * physics_dt_) physics_step();
  update_outputs();
}

void Simulator::update_outputs() {
  // Truth in the dynamics' layout (through its own conversion).
  const double* x = plant_.x();
  double R[9];
  quad::rotation_zxy(x[quad::kPhi], x[quad::kTheta], x[quad::kPsi], R);
  odom_.stamp = Stamp::from_seconds(t_);
  odom_.position = {x[quad::kX], x[quad::kY], x[quad::kZ]};
  quad::quaternion_from_rotation(R, odom_.orientation.data());
  for (int c = 0; c < 3; ++c)
    odom_.linear_velocity[static_cast<std::size_t>(c)] =
        R[c] * x[quad::kVx] + R[3 + c] * x[quad::kVy] + R[6 + c] * x[quad::kVz];
  odom_.angular_velocity = {x[quad::kP], x[quad::kQ], x[quad::kR]};
  if (!dyn_->state_from_odometry(odom_, x_true_.data(), &conv_error_)) ++rejected_states_;
  if (use_truth_) {
    std::copy(x_true_.begin(), x_true_.end(), x_est_.begin());
    have_est_ = true;
    return;
  }
  const Estimate& e = estimator_.estimate();
  odom_.position = e.position;
  quad::quaternion_from_rotation(e.R.data(), odom_.orientation.data());
  const double* Re = e.R.data();
  for (int c = 0; c < 3; ++c)
    odom_.linear_velocity[static_cast<std::size_t>(c)] =
        Re[c] * e.velocity[0] + Re[3 + c] * e.velocity[1] + Re[6 + c] * e.velocity[2];
  odom_.angular_velocity = e.rates;
  if (dyn_->state_from_odometry(odom_, x_est_.data(), &conv_error_)) {
    have_est_ = true;
  } else {
    ++rejected_states_;  // keep the previous estimate
  }
}

// ---- executive interface -----------------------------------------------------

StateSample Simulator::latest_state() {
  if (row_pending_) commit_row();
  StateSample s;
  s.time = t_;
  s.x = have_est_ ? x_est_.data() : nullptr;
  s.fresh = have_est_;
  // start a trajectory row: t, true, estimated
  std::fill(row_.begin(), row_.end(), 0.0);
  row_[0] = t_;
  for (int i = 0; i < nx_; ++i) {
    row_[static_cast<std::size_t>(1 + i)] = x_true_[static_cast<std::size_t>(i)];
    row_[static_cast<std::size_t>(1 + nx_ + i)] = x_est_[static_cast<std::size_t>(i)];
  }
  const int wc = 1 + 2 * nx_ + nu_;
  for (int i = 0; i < 4; ++i) row_[static_cast<std::size_t>(wc + i)] = plant_.w()[i];
  for (int i = 0; i < 3; ++i) row_[static_cast<std::size_t>(wc + 4 + i)] = wind_f_[static_cast<std::size_t>(i)];
  row_pending_ = true;
  return s;
}

void Simulator::send_command(const CommandOut& cmd) {
  if (cmd.u == nullptr) return;
  for (int i = 0; i < nu_; ++i) row_[static_cast<std::size_t>(1 + 2 * nx_ + i)] = cmd.u[i];
  row_[static_cast<std::size_t>(ncols_ - 1)] = cmd.failsafe ? 1.0 : 0.0;
  if (!dyn_->command_to_actuators(cmd.u, &actuators_, &conv_error_) || actuators_.velocity.size() != 4) {
    ++rejected_commands_;  // NaN or unusable: the previous command stays applied
    return;
  }
  double delay = fixed_delay_ ? delay_ : cmd.computation_time;
  if (!(delay >= 0.0) || !std::isfinite(delay)) delay = 0.0;
  Pending pc;
  pc.time = cmd.time + delay;
  for (int i = 0; i < 4; ++i) pc.w[static_cast<std::size_t>(i)] = actuators_.velocity[static_cast<std::size_t>(i)];
  if (q_size_ == kQueue) {  // more commands in flight than slots: drop the oldest
    q_head_ = (q_head_ + 1) % kQueue;
    --q_size_;
  }
  // keep the queue ordered by application time (a later command with a
  // shorter delay overtakes: insert in place)
  int pos = q_size_;
  while (pos > 0) {
    const int prev = (q_head_ + pos - 1) % kQueue;
    if (queue_[static_cast<std::size_t>(prev)].time <= pc.time) break;
    queue_[static_cast<std::size_t>((q_head_ + pos) % kQueue)] = queue_[static_cast<std::size_t>(prev)];
    --pos;
  }
  queue_[static_cast<std::size_t>((q_head_ + pos) % kQueue)] = pc;
  ++q_size_;
}

void Simulator::report(const IterationReport& r) {
  if (r.reference && landing_index_ >= 0)
    landing_phase_ = r.reference->extension[static_cast<std::size_t>(landing_index_)] != 0.f;
  if (!row_pending_) return;
  const std::size_t c = static_cast<std::size_t>(1 + 2 * nx_ + nu_ + 7);
  row_[c] = r.min_cost;
  row_[c + 1] = r.iteration_ms;
  row_[c + 2] = r.reference ? r.reference->goal_index : 0;
  row_[c + 3] = (r.failsafe_state != 0 || row_[c + 3] != 0.0) ? 1.0 : 0.0;
  commit_row();
}

void Simulator::commit_row() {
  row_pending_ = false;
  if (!file_) return;
  std::copy(row_.begin(), row_.end(), rows_.begin() + static_cast<std::ptrdiff_t>(nrows_) * ncols_);
  if (++nrows_ >= flush_every_) flush_rows();
}

void Simulator::flush_rows() {
  if (!file_) return;
  for (int r = 0; r < nrows_; ++r) {
    const double* v = rows_.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(ncols_);
    char* out = line_.data();
    std::size_t left = line_.size();
    for (int c = 0; c < ncols_; ++c) {
      const int n = std::snprintf(out, left, c == 0 ? "%.4f" : ",%.7g", v[c]);
      if (n < 0 || static_cast<std::size_t>(n) >= left) break;
      out += n;
      left -= static_cast<std::size_t>(n);
    }
    if (left > 1) { *out++ = '\n'; *out = '\0'; }
    std::fputs(line_.data(), file_);
  }
  nrows_ = 0;
  std::fflush(file_);
}

bool Simulator::finished(std::string* reason) const {
  if (!done_) return false;
  if (reason) *reason = done_reason_;
  return true;
}

void Simulator::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (row_pending_) commit_row();
  if (file_) {
    flush_rows();
    std::fclose(file_);
    file_ = nullptr;
  }
}

void Simulator::wind_stats(double* mean, double* stddev) const {
  for (int i = 0; i < 3; ++i) {
    const double n = wind_n_ > 0 ? static_cast<double>(wind_n_) : 1.0;
    mean[i] = wind_sum_[i] / n;
    stddev[i] = std::sqrt(std::max(0.0, wind_sq_[i] / n - mean[i] * mean[i]));
  }
}

std::vector<Metric> Simulator::metrics() const {
  const double time = done_ ? end_time_ : t_;
  double wm[3], ws[3];
  wind_stats(wm, ws);
  std::vector<Metric> m;
  m.push_back({"n_collisions", static_cast<double>(n_collisions_)});
  m.push_back({"completion_percent", progress_.percent()});
  m.push_back({"time_s", time});
  m.push_back({"distance_m", distance_});
  m.push_back({"mean_speed_mps", time > 0.0 ? distance_ / time : 0.0});
  m.push_back({"max_speed_mps", max_speed_});
  m.push_back({"energy_wh", energy_wh_});
  m.push_back({"goals_reached", static_cast<double>(progress_.goals_reached())});
  m.push_back({"mission_complete", mission_complete_ ? 1.0 : 0.0});
  m.push_back({"model_error_mass", mass_factor_});
  m.push_back({"model_error_inertia", inertia_factor_});
  m.push_back({"wind_force_mean_x", wm[0]});
  m.push_back({"wind_force_mean_y", wm[1]});
  m.push_back({"wind_force_std_x", ws[0]});
  m.push_back({"wind_force_std_y", ws[1]});
  m.push_back({"estimator_position_rmse_m",
               est_err_n_ > 0 ? std::sqrt(est_err_sq_ / static_cast<double>(est_err_n_)) : 0.0});
  m.push_back({"rejected_states", static_cast<double>(rejected_states_)});
  m.push_back({"rejected_commands", static_cast<double>(rejected_commands_)});
  return m;
}

}  // namespace sim
}  // namespace mppi
