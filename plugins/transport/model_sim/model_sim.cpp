// `model_sim` transport (model_sim.hpp).
#include "model_sim.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "mppi/mission.hpp"

namespace mppi::plugins {

void ModelSim::start() {
  if (!dyn_) throw PluginError("model_sim needs the pipeline's dynamics plugin");
}

StateSample ModelSim::latest_state() {
  StateSample s;
  s.time = t_;
  s.x = x_.data();
  s.fresh = fresh_;
  fresh_ = false;
  return s;
}

void ModelSim::send_command(const CommandOut& cmd) {
  if (!cmd.u) return;
  const double d = delay_ >= 0.0 ? delay_ : std::max(0.0, cmd.computation_time);
  // The command takes effect at the time of its state plus the delay, never in the past.
  const double at = std::max(t_, cmd.time + d);
  if (count_ == kQueue) pop_into_current();  // full: the oldest takes effect now
  Pending& p = queue_[(head_ + count_) % kQueue];
  p.time = at;
  std::copy(cmd.u, cmd.u + nu_, p.u.begin());
  std::copy(cmd.u, cmd.u + nu_, last_cmd_.begin());
  ++count_;
  ++commands_;
}

void ModelSim::report(const IterationReport& r) {
  if (!traj_) return;
  std::fprintf(traj_, "%.6f", t_);
  for (int i = 0; i < nx_; ++i) std::fprintf(traj_, ",%.9g", static_cast<double>(x_[i]));
  for (int j = 0; j < nu_; ++j) std::fprintf(traj_, ",%.9g", static_cast<double>(last_cmd_[j]));
  std::fprintf(traj_, ",%.9g,%.6f,%d,%d\n", r.min_cost, r.iteration_ms,
               r.reference ? r.reference->goal_index : 0, r.failsafe_state);
}

void ModelSim::stop() {
  if (traj_) {
    std::fclose(traj_);
    traj_ = nullptr;
  }
}

ModelSim::~ModelSim() { stop(); }

void ModelSim::advance_to(double t) {
  const double eps = 1e-12;
  while (t_ < t - eps) {
    apply_due();
    double next = std::min(t, t_ + step_);
    if (count_ > 0 && queue_[head_].time > t_ + eps) next = std::min(next, queue_[head_].time);
    integrate(next - t_);
    t_ = next;
  }
  t_ = std::max(t_, t);
  apply_due();
  fresh_ = true;
}

bool ModelSim::finished(std::string* reason) const {
  if (goal_reached_) {
    if (reason) *reason = "model_sim: last goal reached";
    return true;
  }
  if (!finite_) {
    if (reason) *reason = "model_sim: the state became non-finite";
    return true;
  }
  return false;
}

std::vector<Metric> ModelSim::metrics() const {
  return {{"distance_m", distance_},
          {"time_s", t_},
          {"goals_reached", progress_ ? static_cast<double>(progress_->goals_reached()) : 0.0},
          {"commands", static_cast<double>(commands_)}};
}

void ModelSim::on_declare_parameters(ParameterDeclarer& p) {
  p.add("initial_state", &initial_state_, std::vector<double>{})
      .describe("start state in the dynamics' layout; empty: at rest at the mission's start "
                "position and yaw");
  p.add("delay", &delay_, -1.0)
      .at_least(-1.0).unit("s")
      .describe("time from a state to its command taking effect; negative: the measured "
                "computation time");
  p.add("trajectory", &write_trajectory_, true)
      .describe("write trajectory.csv (true state and command per control step) in the "
                "output folder");
  p.add("step", &step_param_, 0.0)
      .at_least(0.0).unit("s")
      .describe("integration step of the simulator, 0 or in [1e-05, 10] s; 0: the controller's dt");
}

bool ModelSim::on_validate(std::string* error) const {
  if (step_param_ != 0.0 && !(step_param_ >= 1e-5 && step_param_ <= 10.0)) {
    *error = fmt::format("step {} s must be 0 (the controller's dt) or in [1e-05, 10] s", step_param_);
    return false;
  }
  if (delay_ < 0.0 && delay_ != -1.0) {
    *error = fmt::format("delay {} s is negative; use -1 (measured computation time) or >= 0",
                         delay_);
    return false;
  }
  return true;
}

void ModelSim::on_init(const InitContext& ctx) {
  dyn_ = ctx.dynamics;
  if (!dyn_) throw PluginError("model_sim needs a dynamics plugin in the pipeline");
  nx_ = dyn_->nx();
  nu_ = dyn_->nu();
  if (nx_ <= 0 || nu_ <= 0 || nu_ > static_cast<int>(Pending{}.u.size()))
    throw PluginError(fmt::format("unsupported dynamics sizes nx={} nu={}", nx_, nu_));
  step_ = step_param_ > 0.0 ? step_param_ : ctx.dt;
  if (!(step_ > 0.0)) step_ = 0.01;
  x_.assign(nx_, 0.f);
  x_next_.assign(nx_, 0.f);
  u_.assign(nu_, 0.f);
  if (!initial_state_.empty()) {
    if (static_cast<int>(initial_state_.size()) != nx_)
      throw PluginError(fmt::format(
          "initial_state has {} values but the dynamics' state has {}; give all {} or leave "
          "it empty",
          initial_state_.size(), nx_, nx_));
    for (int i = 0; i < nx_; ++i) x_[i] = static_cast<float>(initial_state_[i]);
  } else if (ctx.mission) {
    OdometryData odom;
    odom.position = ctx.mission->start_position;
    const double h = 0.5 * ctx.mission->start_yaw;
    odom.orientation = {0.0, 0.0, std::sin(h), std::cos(h)};
    std::string why;
    if (!dyn_->state_from_odometry(odom, x_.data(), &why)) {
      std::fill(x_.begin(), x_.end(), 0.f);
      for (int i = 0; i < std::min(3, nx_); ++i)
        x_[i] = static_cast<float>(ctx.mission->start_position[i]);
    }
  }
  dyn_->normalize_state(x_.data());
  dyn_->nominal_control(u_.data());
  std::copy(u_.begin(), u_.end(), last_cmd_.begin());
  if (ctx.mission && !ctx.mission->goals.empty())
    progress_ = std::make_unique<MissionProgress>(*ctx.mission);
  last_pos_ = dyn_->pose(x_.data()).position;
  if (progress_) progress_->add(last_pos_.data());
  t_ = 0.0;
  fresh_ = true;
  if (write_trajectory_ && !ctx.output_dir.empty()) open_trajectory(ctx.output_dir);
}

void ModelSim::pop_into_current() {
  std::copy(queue_[head_].u.begin(), queue_[head_].u.begin() + nu_, u_.begin());
  head_ = (head_ + 1) % kQueue;
  --count_;
}

void ModelSim::apply_due() {
  while (count_ > 0 && queue_[head_].time <= t_ + 1e-12) pop_into_current();
}

void ModelSim::open_trajectory(const std::string& dir) {
  const std::string path = dir + "/trajectory.csv";
  traj_ = std::fopen(path.c_str(), "w");
  if (!traj_)
    throw PluginError(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
  traj_buffer_.resize(1 << 16);
  std::setvbuf(traj_, traj_buffer_.data(), _IOFBF, traj_buffer_.size());
  std::string header = "t";
  for (const auto& e : dyn_->state_spec().elements) header += ",true_" + e.name;
  for (const auto& e : dyn_->control_spec().elements) header += ",cmd_" + e.name;
  header += ",cost,iteration_ms,goal_index,failsafe\n";
  std::fputs(header.c_str(), traj_);
}

void ModelSim::integrate(double h) {
  if (h <= 0.0) return;
  BatchView<const float> xv{x_.data(), 1, nx_, 1, 1};
  BatchView<const float> uv{u_.data(), 1, nu_, 1, 1};
  BatchView<float> xn{x_next_.data(), 1, nx_, 1, 1};
  dyn_->step(xv, uv, static_cast<float>(h), xn);
  dyn_->normalize_state(x_next_.data());
  for (int i = 0; i < nx_; ++i) {
    if (!std::isfinite(x_next_[i])) finite_ = false;
  }
  if (!finite_) return;  // keep the last finite state
  std::swap(x_, x_next_);
  const Pose pose = dyn_->pose(x_.data());
  const std::array<double, 3>& p = pose.position;
  distance_ += std::sqrt((p[0] - last_pos_[0]) * (p[0] - last_pos_[0]) +
                         (p[1] - last_pos_[1]) * (p[1] - last_pos_[1]) +
                         (p[2] - last_pos_[2]) * (p[2] - last_pos_[2]));
  last_pos_ = p;
  if (progress_) {
    progress_->add(pose);
    if (progress_->all_reached()) goal_reached_ = true;
  }
}

}  // namespace mppi::plugins
