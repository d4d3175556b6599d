// mppi_sim: the built-in simulator (plant, wind, sensors, estimator, world,
// mission, metrics) as its own process, talking ROS 2 over DDS.
//
//   mppi_sim CONFIG [--set a.b=v]... [--output DIR] [--seed S] [--domain N] [--namespace NS]
//            [--free-run] [--rate HZ] [--duration S] [--command-type actuators|wrench] ...
//
// CONFIG is a pipeline YAML whose transport is the `simulator` plugin (the
// dynamics gives the conversions, world/map the obstacles, mission the goals).
// The simulator plugin is loaded through the registry and driven here:
// each step it publishes the estimate on `odom`, the truth on
// `ground_truth/odom` and the time on `/clock`, takes the command
// (actuator_msgs/Actuators on command/motor_speed or geometry_msgs/WrenchStamped
// on command/wrench) and advances. Lock-step (default): the step waits for the
// command stamped with that step's time, or for the controller's `mppi/step`
// acknowledgement (a step without a command), so nothing depends on wall-clock
// speed. --free-run paces the steps on the wall clock and applies the latest command.
// At the end it publishes `sim/status` (finished=true, reason) and writes
// summary.json, trajectory.csv (through the simulator plugin) and the figures.
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <fmt/format.h>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "dds_node.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "mppi/config.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/executive.hpp"
#include "mppi/mission.hpp"
#include "mppi/pipeline.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"

namespace fs = std::filesystem;
using namespace mppi;
using namespace mppi::dds;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

/// Latest command received, with its stamp (listener thread -> main loop).
struct CommandInbox : fdds::DataReaderListener {
  bool wrench = false;
  std::mutex mu;
  std::condition_variable cv;
  std::vector<double> values;  // rotor speeds, or force xyz + torque xyz
  double stamp = -1e300;
  double ack = -1e300;
  std::uint64_t received = 0;
  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    if (wrench) {
      geometry_msgs::msg::dds_::WrenchStamped_ m;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        WrenchData w;
        from_wire(m, &w);
        std::lock_guard<std::mutex> lk(mu);
        values = {w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2]};
        stamp = w.stamp.seconds();
        ++received;
      }
    } else {
      actuator_msgs::msg::dds_::Actuators_ m;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        std::lock_guard<std::mutex> lk(mu);
        values = m.velocity();
        stamp = from_wire(m.header().stamp()).seconds();
        ++received;
      }
    }
    cv.notify_all();
  }
};

struct AckInbox : fdds::DataReaderListener {
  CommandInbox* box = nullptr;
  void on_data_available(fdds::DataReader* r) override {
    rosgraph_msgs::msg::dds_::Clock_ m;
    fdds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(box->mu);
      box->ack = std::max(box->ack, from_wire(m.clock()).seconds());
    }
    box->cv.notify_all();
  }
};

/// The wire carries rotor speeds or a wrench; the simulator takes the
/// dynamics' control vector. Invert the dynamics' own forward conversion
/// (command_to_actuators / command_to_wrench) by damped Gauss-Newton from the
/// previous command: no vehicle knowledge here. Returns the residual (inf on failure).
double invert_command(const Dynamics& dyn, bool wrench, const std::vector<double>& target, std::vector<float>* u) {
  const int nu = dyn.nu();
  const int m = static_cast<int>(target.size());
  auto forward = [&](const std::vector<float>& uu, Eigen::VectorXd* y) {
    std::string why;
    if (wrench) {
      WrenchData w;
      if (!dyn.command_to_wrench(uu.data(), &w, &why)) return false;
      *y = Eigen::VectorXd(6);
      (*y) << w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2];
    } else {
      ActuatorsData a;
      if (!dyn.command_to_actuators(uu.data(), &a, &why) || static_cast<int>(a.velocity.size()) != m) return false;
      *y = Eigen::Map<const Eigen::VectorXd>(a.velocity.data(), m);
    }
    return y->size() == m;
  };
  const Eigen::Map<const Eigen::VectorXd> tgt(target.data(), m);
  Eigen::VectorXd y;
  if (!forward(*u, &y)) return std::numeric_limits<double>::infinity();
  double err = (y - tgt).norm();
  const double scale = std::max(1.0, tgt.norm());
  double mu = 1e-6;
  for (int it = 0; it < 40 && err > 1e-7 * scale; ++it) {
    Eigen::MatrixXd J(m, nu);
    for (int j = 0; j < nu; ++j) {
      std::vector<float> up = *u;
      const float h = 1e-3f * std::max(1.0f, std::fabs(up[j]));
      up[j] += h;
      Eigen::VectorXd yp;
      if (!forward(up, &yp)) return std::numeric_limits<double>::infinity();
      J.col(j) = (yp - y) / static_cast<double>(h);
    }
    const Eigen::VectorXd g = J.transpose() * (y - tgt);
    Eigen::MatrixXd H = J.transpose() * J;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal().array() += mu * (1.0 + H.diagonal().array());
      const Eigen::VectorXd du = -A.ldlt().solve(g);
      std::vector<float> un = *u;
      for (int j = 0; j < nu; ++j) un[j] += static_cast<float>(du[j]);
      Eigen::VectorXd yn;
      if (forward(un, &yn) && (yn - tgt).norm() < err) {
        *u = un;
        y = yn;
        err = (yn - tgt).norm();
        mu = std::max(mu * 0.1, 1e-9);
        improved = true;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) break;  // at the best reachable point (e.g. saturated rotors)
  }
  return err / scale;
}

void make_plots(const std::string& out, bool quiet) {
  std::string script;
  for (const char* dir : {MPPI_SOURCE_SCRIPTS_DIR, MPPI_INSTALL_SCRIPTS_DIR}) {
    const fs::path p = fs::path(dir) / "plot_run.py";
    if (fs::exists(p)) { script = p.string(); break; }
  }
  if (script.empty()) {
    std::fprintf(stderr, "mppi_sim: plot_run.py not found; skipping figures\n");
    return;
  }
  const std::string cmd = fmt::format("'/usr/bin/python3' '{}' '{}'{}", script, out, quiet ? " >/dev/null 2>&1" : "");
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "mppi_sim: plotting failed (%s)\n", cmd.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi_sim: the built-in simulator as its own process over DDS (ROS 2 on the wire)"};
  std::string config, output, ns, command_type = "actuators", profile, security_dir, identity = "sim";
  std::vector<std::string> sets, interfaces, peers;
  std::int64_t seed = -1;
  int domain = 0;
  bool free_run = false, quiet = false, no_plots = false, network = false, shm = false;
  double rate = 0.0, duration = -1.0, lockstep_timeout = 30.0;
  app.add_option("config", config, "pipeline YAML with transport: simulator")->required()->check(CLI::ExistingFile);
  app.add_option("--set", sets, "override a key, e.g. --set transport.params.wind=false (repeatable)");
  app.add_option("--output,-o", output, "output folder (overrides run.output)");
  app.add_option("--seed", seed, "trial seed (wind, noise, model error); default controller.seed");
  app.add_option("--domain", domain, "DDS domain id (ROS_DOMAIN_ID)")->check(CLI::Range(0, 232));
  app.add_option("--namespace", ns, "ROS 2 namespace of the topics, e.g. /uav1");
  app.add_option("--command-type", command_type, "actuators (command/motor_speed) or wrench (command/wrench)")
      ->check(CLI::IsMember({"actuators", "wrench"}));
  app.add_flag("--free-run", free_run, "pace on the wall clock and apply the latest command (default: lock-step)");
  app.add_option("--rate", rate, "steps per second (default controller.rate)")->check(CLI::PositiveNumber);
  app.add_option("--duration", duration, "stop after this many simulated seconds (default run.duration, 0 = mission)");
  app.add_option("--lockstep-timeout", lockstep_timeout, "give up when no command comes for this long [wall s]")
      ->check(CLI::PositiveNumber);
  app.add_flag("--network", network, "use real network interfaces (default: loopback 127.0.0.1 only)");
  app.add_option("--interface", interfaces, "with --network: UDPv4 interface address (repeatable)");
  app.add_option("--peer", peers, "unicast discovery peer address (repeatable)");
  app.add_flag("--shm", shm, "enable the Fast DDS shared-memory transport");
  app.add_option("--profile", profile, "Fast DDS XML profiles file")->check(CLI::ExistingFile);
  app.add_option("--security-dir", security_dir, "DDS-Security files made by scripts/make_test_certs.sh");
  app.add_option("--identity", identity, "identity name in --security-dir (default: sim)");
  app.add_flag("--no-plots", no_plots, "do not make the PNG figures");
  app.add_flag("--quiet,-q", quiet, "less output");
  CLI11_PARSE(app, argc, argv);

  StderrLogger logger(quiet ? Logger::Level::kWarn : Logger::Level::kInfo);
  PipelineConfig cfg;
  try {
    cfg = load_pipeline(config, sets);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "mppi_sim: %s\n", e.what());
    return 2;
  }
  if (seed >= 0) cfg.controller.seed = seed;
  if (!output.empty()) cfg.run.output = output;
  const std::string out = cfg.run.output;
  if (duration < 0) duration = cfg.run.duration;
  if (rate <= 0) rate = cfg.controller.rate;
  const double period = 1.0 / rate;
  if (!out.empty()) {
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) {
      std::fprintf(stderr, "mppi_sim: cannot create output folder '%s': %s\n", out.c_str(), ec.message().c_str());
      return 2;
    }
  }

  RegistryOptions ro;
  ro.plugin_paths = cfg.plugin_paths;
  Registry registry(ro);
  BuildOptions bo;
  bo.with_optimizer = false;
  bo.output_dir = out;
  std::string error;
  auto lp = build_pipeline(cfg, registry, bo, &logger, &error);
  if (!lp) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return 2;
  }
  Transport& sim = *lp->transport;
  if (sim.clock_mode() != ClockMode::kSimulated) {
    std::fprintf(stderr, "mppi_sim: %s: transport '%s' is not a simulator (use transport: {plugin: simulator})\n",
                 cfg.file.c_str(), cfg.transport.plugin.c_str());
    return 2;
  }
  const Dynamics& dyn = *lp->dynamics;
  const int nx = dyn.nx(), nu = dyn.nu();
  const bool wrench = command_type == "wrench";

  NodeOptions no;
  no.domain_id = domain;
  no.node_name = "mppi_sim";
  no.node_namespace = ns;
  no.loopback_only = !network;
  no.interfaces = interfaces;
  no.peers = peers;
  no.shared_memory = shm;
  no.profile_file = profile;
  if (!security_dir.empty()) {
    no.security.enabled = true;
    no.security.identity_ca = security_dir + "/ca.pem";
    no.security.identity_certificate = security_dir + "/" + identity + ".pem";
    no.security.private_key = security_dir + "/" + identity + ".key";
    no.security.permissions_ca = security_dir + "/ca.pem";
    no.security.governance = security_dir + "/governance.p7s";
    no.security.permissions = security_dir + "/permissions.p7s";
  }
  auto node = Node::create(no, &error);
  if (!node) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return 2;
  }
  QosSpec q;  // ROS 2 default: reliable, volatile, keep last 10
  CommandInbox inbox;
  inbox.wrench = wrench;
  AckInbox acks;
  acks.box = &inbox;
  auto* odom_w = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", q, &error);
  auto* truth_w = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("ground_truth/odom", q, &error);
  auto* clock_w = node->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/clock", q, &error);
  auto* status_w = node->make_writer<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>("sim/status", q, &error);
  fdds::DataReader* cmd_r =
      wrench ? node->make_reader<geometry_msgs::msg::dds_::WrenchStamped_PubSubType>("command/wrench", q, &inbox, &error)
             : node->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", q, &inbox, &error);
  auto* ack_r = node->make_reader<rosgraph_msgs::msg::dds_::Clock_PubSubType>("mppi/step", q, &acks, &error);
  if (!odom_w || !truth_w || !clock_w || !status_w || !cmd_r || !ack_r || !node->announce(&error)) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  // The simulator scores the mission with the reference the controller would track (its landing leg).
  ReferenceProvider* tracker = lp->reference.get();
  std::vector<float> u(nu, 0.f);
  dyn.nominal_control(u.data());
  std::uint64_t steps = 0, timeouts = 0, bad_commands = 0, applied = 0, repeats = 0;
  double worst_residual = 0.0;
  std::string stop_reason;
  bool ok = true;
  try {
    sim.start();
    // Wait for a controller (its command reader matched our... its command writer matched our reader).
    if (!quiet) logger.info(fmt::format("mppi_sim: domain {} namespace '{}', {} at {} Hz; waiting for a controller",
                                        domain, ns, free_run ? "free-run" : "lock-step", rate));
    const auto wait_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(lockstep_timeout);
    while (!g_stop.load()) {
      // The controller's command writer, and its readers of our odom and clock,
      // must all be matched: volatile samples written before are lost.
      fdds::SubscriptionMatchedStatus st;
      cmd_r->get_subscription_matched_status(st);
      fdds::PublicationMatchedStatus po, pc;
      odom_w->get_publication_matched_status(po);
      clock_w->get_publication_matched_status(pc);
      if (st.current_count > 0 && po.current_count > 0 && pc.current_count > 0) break;
      if (std::chrono::steady_clock::now() > wait_end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    double t = sim.now();
    const double t0 = t;
    auto next_tick = std::chrono::steady_clock::now();
    OdometryData od;
    nav_msgs::msg::dds_::Odometry_ wire;
    rosgraph_msgs::msg::dds_::Clock_ ck;
    while (!g_stop.load()) {
      StateSample s = sim.latest_state();
      const Stamp st = Stamp::from_seconds(t);
      const double t_wire = st.seconds();
      if (s.x) {
        if (tracker) {
          ReferenceInput in;
          in.time = t;
          in.state = s.x;
          in.pose = dyn.pose(s.x);
          tracker->update(in);
        }
        if (dyn.odometry_from_state(s.x, &od, &error)) {
          od.stamp = st;
          od.frame_id = "world";
          od.child_frame_id = "base_link";
          to_wire(od, &wire);
          odom_w->write(&wire);
        }
      }
      if (const float* xt = sim.true_state()) {
        if (dyn.odometry_from_state(xt, &od, &error)) {
          od.stamp = st;
          od.frame_id = "world";
          od.child_frame_id = "base_link";
          to_wire(od, &wire);
          truth_w->write(&wire);
        }
      }
      to_wire(st, &ck.clock());
      clock_w->write(&ck);

      // ---- the command for this step
      std::vector<double> values;
      bool have = false;
      {
        std::unique_lock<std::mutex> lk(inbox.mu);
        if (!free_run) {
          // A volatile reader that matches our writer late ignores what was
          // written before: repeat this step's odometry and clock every
          // 0.25 s (wall) until the controller answers (it drops duplicates).
          const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(lockstep_timeout);
          bool got = false;
          while (true) {
            got = inbox.cv.wait_for(lk, std::chrono::milliseconds(250), [&] {
              return g_stop.load() || inbox.stamp >= t_wire - 1e-6 || inbox.ack >= t_wire - 1e-6;
            });
            if (got || std::chrono::steady_clock::now() > give_up) break;
            lk.unlock();
            if (s.x && dyn.odometry_from_state(s.x, &od, &error)) {
              od.stamp = st;
              od.frame_id = "world";
              od.child_frame_id = "base_link";
              to_wire(od, &wire);
              odom_w->write(&wire);
            }
            clock_w->write(&ck);
            ++repeats;
            lk.lock();
          }
          if (!got) {
            ++timeouts;
            stop_reason = fmt::format("error: lock-step: no command for t={:.3f} s within {} s (is the controller "
                                      "running on domain {} with lockstep: true?)", t, lockstep_timeout, domain);
            ok = false;
            break;
          }
          have = inbox.stamp >= t_wire - 1e-6;
        } else {
          have = inbox.received > applied;
        }
        if (have) values = inbox.values;
      }
      if (have) {
        ++applied;
        const double res = invert_command(dyn, wrench, values, &u);
        if (std::isfinite(res) && res < 1e-3) {
          worst_residual = std::max(worst_residual, res);
          CommandOut c;
          c.time = t;
          c.u = u.data();
          sim.send_command(c);
        } else {
          ++bad_commands;  // the previous command stays applied
          if (bad_commands <= 3) logger.warn(fmt::format("mppi_sim: command at t={:.3f} s cannot be applied "
                                                         "(residual {:.3g})", t, res));
        }
      }
      IterationReport rep;
      rep.iteration = steps;
      rep.time = t - t0;
      rep.reference = tracker ? &tracker->current() : nullptr;
      sim.report(rep);
      ++steps;
      std::string why;
      if (sim.finished(&why)) { stop_reason = why; break; }
      if (duration > 0 && t - t0 >= duration - 1e-9) { stop_reason = "duration"; break; }
      t = t0 + static_cast<double>(steps) * period;
      sim.advance_to(t);
      if (free_run) {
        next_tick += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(period));
        std::this_thread::sleep_until(next_tick);
      }
    }
    if (g_stop.load() && stop_reason.empty()) stop_reason = "signal";
  } catch (const std::exception& e) {
    ok = false;
    stop_reason = std::string("error: ") + e.what();
  }
  // Tell the controller the run is over (reliable; wait a little for the acknowledgement).
  {
    diagnostic_msgs::msg::dds_::DiagnosticArray_ arr;
    diagnostic_msgs::msg::dds_::DiagnosticStatus_ s;
    s.level(0);
    s.name("mppi_sim");
    s.message(stop_reason);
    s.hardware_id("mppi_sim");
    diagnostic_msgs::msg::dds_::KeyValue_ kv;
    kv.key("finished");
    kv.value("true");
    s.values().push_back(kv);
    arr.status().push_back(s);
    status_w->write(&arr);
    status_w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }
  sim.stop();
  RunResult rr;
  rr.ok = ok;
  rr.stop_reason = stop_reason;
  rr.iterations = steps;
  rr.metrics = sim.metrics();
  rr.metrics.push_back({"sim_steps", static_cast<double>(steps)});
  rr.metrics.push_back({"sim_commands_applied", static_cast<double>(applied)});
  rr.metrics.push_back({"sim_commands_rejected", static_cast<double>(bad_commands)});
  rr.metrics.push_back({"sim_command_inversion_residual_max", worst_residual});
  rr.metrics.push_back({"sim_lockstep_timeouts", static_cast<double>(timeouts)});
  rr.metrics.push_back({"sim_lockstep_repeats", static_cast<double>(repeats)});
  if (!out.empty()) {
    if (!write_summary((fs::path(out) / "summary.json").string(), rr, cfg.effective_json, &error))
      std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    if (cfg.run.plots && !no_plots) make_plots(out, quiet);
  }
  std::printf("stop: %s\n", stop_reason.c_str());
  for (const auto& m : rr.metrics) {
    for (const char* k : {"n_collisions", "completion_percent", "time_s", "distance_m", "goals_reached", "sim_steps"})
      if (m.key == k) std::printf("%s: %g\n", k, m.value);
  }
  (void)nx;
  return ok ? 0 : 1;
}
