#include "mppi/run_record/run_messages.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "mppi/dynamics.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi::run_record {

namespace {

void time(Cdr& c, double seconds) {
  const std::uint64_t ns = to_ns(seconds);
  c.i32(static_cast<std::int32_t>(ns / 1'000'000'000ull));
  c.u32(static_cast<std::uint32_t>(ns % 1'000'000'000ull));
}
void header(Cdr& c, double seconds, const std::string& frame) {
  time(c, seconds);
  c.str(frame);
}
void vec3(Cdr& c, double x, double y, double z) {
  c.f64(x);
  c.f64(y);
  c.f64(z);
}
void pose(Cdr& c, const Pose& p) {
  vec3(c, p.position[0], p.position[1], p.position[2]);
  for (double q : p.orientation) c.f64(q);
}
void color(Cdr& c, float r, float g, float b, float a) {
  c.f32(r);
  c.f32(g);
  c.f32(b);
  c.f32(a);
}
/// visualization_msgs/msg/Marker, a line strip through `points` poses.
template <class PointAt>
void line_strip(Cdr& c, double t, const std::string& ns, int id, int n, PointAt&& at, float width,
                const float rgba[4]) {
  header(c, t, "world");
  c.str(ns);
  c.i32(id);
  c.i32(4);  // LINE_STRIP
  c.i32(0);  // ADD
  pose(c, Pose{});
  vec3(c, width, 0, 0);
  color(c, rgba[0], rgba[1], rgba[2], rgba[3]);
  c.i32(0);  // lifetime: forever (replaced by the next iteration's marker of the same id)
  c.u32(0);
  c.b(false);  // frame_locked
  c.seq(n);
  for (int k = 0; k < n; ++k) {
    const auto p = at(k);
    vec3(c, p[0], p[1], p[2]);
  }
  c.seq(0);                     // colors
  c.str("");                    // texture_resource
  header(c, 0, "");             // texture (sensor_msgs/CompressedImage)
  c.str("");
  c.seq(0);
  c.seq(0);                     // uv_coordinates
  c.str("");                    // text
  c.str("");                    // mesh_resource
  c.str("");                    // mesh_file
  c.seq(0);
  c.b(false);                   // mesh_use_embedded_materials
}

}  // namespace

std::uint64_t to_ns(double s) {
  if (!(s > 0)) return 0;
  return static_cast<std::uint64_t>(std::llround(s * 1e9));
}

std::string ChannelDef::qos_yaml() const {
  // rosbag2's form: history 1 keep last, reliability 1 reliable, durability 1
  // transient local / 2 volatile; infinite deadline, lifespan and lease.
  const char* inf = "\n    sec: 2147483647\n    nsec: 4294967295";
  return fmt::format(
      "- history: 1\n  depth: {}\n  reliability: 1\n  durability: {}\n  deadline:{}\n  lifespan:{}\n"
      "  liveliness: 1\n  liveliness_lease_duration:{}\n  avoid_ros_namespace_conventions: false",
      latched ? 1 : 10, latched ? 1 : 2, inf, inf, inf);
}

std::size_t RunMessages::add(const std::string& topic, const std::string& type, bool latched) {
  std::string why;
  ChannelDef d;
  d.topic = topic;
  d.type = type;
  d.schema = ros2msg_schema(type, &why);
  if (d.schema.empty()) throw std::runtime_error(why);
  d.latched = latched;
  channels_.push_back(std::move(d));
  return channels_.size() - 1;
}

void RunMessages::start(const RunInfo& info) {
  info_ = info;
  dyn_ = info.dynamics;
  simulated_ = info.clock == ClockMode::kSimulated;
  channels_.clear();
  odom_ = add("/odom", "nav_msgs/msg/Odometry");
  tf_ = add("/tf", "tf2_msgs/msg/TFMessage");
  if (simulated_) clock_ = add("/clock", "rosgraph_msgs/msg/Clock");
  goal_ = add("/goal_pose", "geometry_msgs/msg/PoseStamped");
  path_ = add("/mppi/optimal_path", "nav_msgs/msg/Path");
  if (info.rollouts > 0) rollouts_ = add("/mppi/rollouts", "visualization_msgs/msg/MarkerArray");
  iter_ = add("/mppi/iteration", "mppi_msgs/msg/Iteration");
  diag_ = add("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray");
  map_ = add("/map", "sensor_msgs/msg/PointCloud2", true);
  channels_[goal_].latched = true;
  command_type_ = Command::kNone;
  if (dyn_ && info.nu > 0) {
    std::vector<float> u(info.nu);
    dyn_->nominal_control(u.data());
    std::string why;
    ActuatorsData a;
    WrenchData w;
    if (dyn_->command_to_actuators(u.data(), &a, &why)) {
      command_type_ = Command::kActuators;
      command_ = add("/command/motor_speed", "actuator_msgs/msg/Actuators");
    } else if (dyn_->command_to_wrench(u.data(), &w, &why)) {
      command_type_ = Command::kWrench;
      command_ = add("/command/wrench", "geometry_msgs/msg/WrenchStamped");
    }
  }
  last_ns_ = 0;
  last_diag_ = -1e9;
  have_goal_ = false;
  last_rollouts_ = 0;
}

void RunMessages::iteration(const RunObservation& o, const Sink& sink) {
  const double t = o.time;
  const std::uint64_t ns = to_ns(t);
  last_ns_ = ns;
  offset_ = o.time - o.elapsed;
  Cdr& c = cdr_;
  if (simulated_) {
    c.clear();
    time(c, t);
    sink(clock_, ns, c.bytes());
  }
  OdometryData odom;
  std::string why;
  const bool have_odom = o.x && dyn_ && dyn_->odometry_from_state(o.x, &odom, &why);
  if (have_odom) {
    c.clear();
    header(c, t, odom.frame_id);
    c.str(odom.child_frame_id);
    vec3(c, odom.position[0], odom.position[1], odom.position[2]);
    for (double q : odom.orientation) c.f64(q);
    for (int i = 0; i < 36; ++i) c.f64(0.0);
    vec3(c, odom.linear_velocity[0], odom.linear_velocity[1], odom.linear_velocity[2]);
    vec3(c, odom.angular_velocity[0], odom.angular_velocity[1], odom.angular_velocity[2]);
    for (int i = 0; i < 36; ++i) c.f64(0.0);
    sink(odom_, ns, c.bytes());
    c.clear();
    c.seq(1);
    header(c, t, odom.frame_id);
    c.str(odom.child_frame_id);
    vec3(c, odom.position[0], odom.position[1], odom.position[2]);
    for (double q : odom.orientation) c.f64(q);
    sink(tf_, ns, c.bytes());
  }
  if (!have_goal_ || o.goal.position != last_goal_.position || o.goal.orientation != last_goal_.orientation) {
    have_goal_ = true;
    last_goal_ = o.goal;
    c.clear();
    header(c, t, "world");
    pose(c, o.goal);
    sink(goal_, ns, c.bytes());
  }
  if (o.u && command_type_ != Command::kNone) {
    c.clear();
    if (command_type_ == Command::kActuators) {
      ActuatorsData a;
      if (dyn_->command_to_actuators(o.u, &a, &why)) {
        header(c, t, "base_link");
        c.seq(0);  // position
        c.seq(a.velocity.size());
        for (double v : a.velocity) c.f64(v);
        c.seq(a.normalized.size());
        for (double v : a.normalized) c.f64(v);
        sink(command_, ns, c.bytes());
      }
    } else {
      WrenchData w;
      if (dyn_->command_to_wrench(o.u, &w, &why)) {
        header(c, t, w.frame_id);
        vec3(c, w.force[0], w.force[1], w.force[2]);
        vec3(c, w.torque[0], w.torque[1], w.torque[2]);
        sink(command_, ns, c.bytes());
      }
    }
  }
  const int steps = info_.horizon + 1, nx = info_.nx;
  if (o.nominal && dyn_) {
    c.clear();
    header(c, t, "world");
    c.seq(steps);
    for (int k = 0; k < steps; ++k) {
      header(c, t + k * info_.dt, "world");
      pose(c, dyn_->pose(o.nominal + static_cast<std::size_t>(k) * nx));
    }
    sink(path_, ns, c.bytes());
  }
  if (o.rollouts && o.rollout_count > 0 && dyn_ && info_.rollouts > 0) {
    c.clear();
    const std::size_t n = static_cast<std::size_t>(o.rollout_count);
    c.seq(n);
    static const float grey[4] = {0.55f, 0.55f, 0.6f, 0.35f};
    for (std::size_t r = 0; r < n; ++r) {
      const float* traj = o.rollouts + r * static_cast<std::size_t>(steps) * nx;
      line_strip(c, t, "rollouts", static_cast<int>(r), steps,
                 [&](int k) { return dyn_->pose(traj + static_cast<std::size_t>(k) * nx).position; }, 0.02f, grey);
    }
    sink(rollouts_, ns, c.bytes());
    last_rollouts_ = n;
  }
  double speed = 0.0;
  if (have_odom)
    speed = std::sqrt(odom.linear_velocity[0] * odom.linear_velocity[0] +
                      odom.linear_velocity[1] * odom.linear_velocity[1] +
                      odom.linear_velocity[2] * odom.linear_velocity[2]);
  c.clear();
  header(c, t, "");
  c.u64(o.iteration);
  c.f64(o.elapsed);
  c.b(o.optimized);
  c.i32(o.failsafe);
  for (double v : {o.sample_ms, o.rollout_ms, o.cost_ms, o.update_ms, o.smooth_ms, o.iteration_ms, o.cycle_ms, o.ess,
                   o.lambda, o.min_cost, o.mean_cost})
    c.f64(v);
  c.i32(o.rejected);
  c.i32(o.goal_index);
  c.f64(speed);
  sink(iter_, ns, c.bytes());
  if (o.elapsed - last_diag_ >= 1.0) {
    last_diag_ = o.elapsed;
    c.clear();
    header(c, t, "");
    c.seq(1);
    c.u8(o.failsafe ? 1 : 0);  // OK, WARN
    c.str("mppi: controller");
    c.str(o.failsafe ? "failsafe engaged" : "optimizing");
    c.str("mppi");
    const std::pair<const char*, std::string> kv[] = {
        {"iteration", std::to_string(o.iteration)},
        {"iteration_ms", fmt::format("{:.3f}", o.iteration_ms)},
        {"ess", fmt::format("{:.1f}", o.ess)},
        {"goal", fmt::format("{}/{}", o.goal_index + 1, o.goal_count)},
    };
    c.seq(4);
    for (const auto& p : kv) {
      c.str(p.first);
      c.str(p.second);
    }
    sink(diag_, ns, c.bytes());
  }
}

void RunMessages::map(const VoxelGrid& g, double elapsed, const Sink& sink) {
  std::vector<float> pts;
  for (int iz = 0; iz < g.nz(); ++iz)
    for (int iy = 0; iy < g.ny(); ++iy)
      for (int ix = 0; ix < g.nx(); ++ix)
        if (g.at(ix, iy, iz) == Cell::kOccupied) {
          const auto p = g.center(ix, iy, iz);
          pts.push_back(static_cast<float>(p[0]));
          pts.push_back(static_cast<float>(p[1]));
          pts.push_back(static_cast<float>(p[2]));
        }
  const double t = elapsed + offset_;
  Cdr& c = cdr_;
  c.clear();
  header(c, t, "world");
  c.u32(1);                                        // height
  c.u32(static_cast<std::uint32_t>(pts.size() / 3));  // width
  c.seq(3);
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    c.str(names[i]);
    c.u32(4 * i);
    c.u8(7);  // FLOAT32
    c.u32(1);
  }
  c.b(false);
  c.u32(12);
  c.u32(static_cast<std::uint32_t>(pts.size() * 4));
  c.bytes(pts.data(), pts.size() * sizeof(float));
  c.b(true);
  sink(map_, to_ns(t), c.bytes());
}

}  // namespace mppi::run_record
