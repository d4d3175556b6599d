// mppi_sim: the built-in simulator (plant, wind, sensors, estimator, world,
// mission, metrics) as its own process, talking ROS 2 over DDS.
//
//   mppi_sim CONFIG [--set a.b=v]... [--output DIR] [--force] [--seed S] [--domain N] [--namespace NS]
//            [--nav2 [--nav2-map MAP.yaml] [--map-odom X Y YAW]]  (Nav2 side of a ground robot: nav2_env.hpp)
//            [--free-run] [--rate HZ] [--duration S] [--command-type actuators|wrench] ...
//
// CONFIG is a pipeline YAML whose transport is the `simulator` plugin (the
// dynamics gives the conversions, world/map the obstacles, mission the goals),
// built with build_pipeline (no optimizer). The simulator side of the
// lock-step protocol (mppi_dds: mppi/dds/lockstep.hpp, simulator_loop.hpp)
// runs it: each step the estimate on `odom`, the truth on `ground_truth/odom`
// and the time on `/clock`, then the command (actuator_msgs/Actuators on
// command/motor_speed or geometry_msgs/WrenchStamped on command/wrench) or the
// controller's `mppi/step` acknowledgement for that step; --free-run paces the
// steps on the wall clock and applies the latest command. At the end
// `sim/status` (finished=true, reason); this program then writes
// summary.json, trajectory.csv (through the simulator plugin) and the figures.
// The output folder follows mppi_run's policy (run_folder.hpp: an earlier
// run's folder is refused, exit 2, unless --force) and gets run.yaml
// (manifest.hpp: program mppi_sim, seed, plugins) once the pipeline is built.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "figures.hpp"
#include "manifest.hpp"
#include "nav2_env.hpp"
#include "mppi/config.hpp"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/simulator_loop.hpp"
#include "mppi/executive.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/px4/sim_link.hpp"
#include "run_folder.hpp"

namespace fs = std::filesystem;
using namespace mppi;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi_sim: the built-in simulator as its own process over DDS (ROS 2 on the wire)"};
  std::string config, output, ns, command_type = "actuators", profile, security_dir, identity = "sim";
  std::vector<std::string> sets, interfaces, peers;
  std::string seed, duration;
  int domain = 0;
  bool free_run = false, quiet = false, no_plots = false, network = false, shm = false, force = false;
  double rate = 0.0, lockstep_timeout = 30.0;
  bool px4 = false;
  std::string px4_ns;
  double px4_loss_timeout = 1.0;
  bool nav2 = false;
  mppi::apps::Nav2EnvOptions nav2_options;
  std::vector<double> map_odom;
  app.add_option("config", config, "pipeline YAML with transport: simulator")->required()->check(CLI::ExistingFile);
  app.add_option("--set", sets, "override a key, e.g. --set transport.params.wind=false (repeatable)");
  app.add_option("--output,-o", output, "output folder (overrides run.output)");
  app.add_flag("--force", force, "replace an earlier run in the output folder (only its files are removed)");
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
  app.add_flag("--px4", px4, "be a PX4 vehicle: uXRCE-DDS topics (fmu/out/vehicle_odometry NED, vehicle_status_v1, "
               "fmu/in/offboard_control_mode and setpoints), Offboard and arming sequence; for the px4 transport");
  app.add_option("--px4-namespace", px4_ns, "with --px4: PX4's client namespace (topics rt/NS/fmu/...)");
  app.add_option("--px4-offboard-loss-timeout", px4_loss_timeout, "with --px4: COM_OF_LOSS_T [simulated s]")
      ->check(CLI::PositiveNumber);
  app.add_flag("--nav2", nav2,
               "play Nav2 around a ground robot (nav2_env.hpp): TF (map -> odom -> base_link), odometry in odom, "
               "commands on cmd_vel (TwistStamped), the path on plan, the costmap with --nav2-map");
  app.add_option("--nav2-map", nav2_options.map_yaml, "with --nav2: a map_server map (YAML) published as Nav2's costmap")
      ->check(CLI::ExistingFile);
  app.add_option("--map-odom", map_odom, "with --nav2: odom's pose in map, x y yaw [m, m, rad] (default 0 0 0)")
      ->expected(3);
  app.add_option("--nav2-inflation", nav2_options.inflation_radius, "with --nav2-map: inflation radius [m]")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-plots", no_plots, "do not make the PNG figures");
  app.add_flag("--quiet,-q", quiet, "less output");
  CLI11_PARSE(app, argc, argv);

  StderrLogger logger(quiet ? Logger::Level::kWarn : Logger::Level::kInfo);
  // Validated like the YAML keys they stand for (controller.seed, run.duration).
  if (!seed.empty()) sets.push_back("controller.seed=" + seed);
  if (!duration.empty()) sets.push_back("run.duration=" + duration);
  PipelineConfig cfg;
  try {
    cfg = load_pipeline(config, sets);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "mppi_sim: %s\n", e.what());
    return exit_code::kConfig;
  }
  if (!output.empty()) cfg.run.output = output;
  const std::string out = cfg.run.output;
  if (rate <= 0) rate = cfg.controller.rate;
  std::string error;
  if (!out.empty() && !apps::prepare_output(out, force, &error)) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return exit_code::kConfig;
  }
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
  auto lp = build_pipeline(cfg, registry, bo, &logger, &error);
  if (!lp) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return exit_code::kBuild;
  }
  Transport& sim = *lp->transport;
  if (sim.clock_mode() != ClockMode::kSimulated) {
    std::fprintf(stderr, "mppi_sim: %s: transport '%s' is not a simulator (use transport: {plugin: simulator})\n",
                 cfg.file.c_str(), cfg.transport.plugin.c_str());
    return 2;
  }
  if (!out.empty()) {
    apps::Manifest man;
    man.program = "mppi_sim";
    man.command_line.assign(argv, argv + argc);
    std::error_code ec;
    man.working_directory = fs::current_path(ec).string();
    man.config_file = cfg.file;
    man.config_yaml = cfg.effective_yaml;
    man.seed = lp->config.controller.seed;
    man.backend = "cpu";  // the simulator runs no optimizer: no GPU to record
    man.plugins = Executive::plugin_records(lp->config, registry);
    if (!apps::write_manifest(out, man, &error)) std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
  }
  mppi::dds::NodeOptions no;
  no.shared_participant = true;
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
  auto node = mppi::dds::Node::create(no, &error);
  if (!node) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return 2;
  }
  mppi::dds::SimulatorLockstep::Options so;
  so.wrench = command_type == "wrench";
  so.timeout = lockstep_timeout;
  if (nav2) {
    so.twist = true;
    so.frame_id = nav2_options.odom_frame;
    so.truth_frame_id = nav2_options.map_frame;  // the truth stays in the simulator's world frame
    so.child_frame_id = nav2_options.base_frame;
  }
  mppi::dds::SimulatorLockstep sim_side(so);
  mppi::apps::Nav2Env nav2_env;
  if (map_odom.size() == 3) nav2_options.map_to_odom = {map_odom[0], map_odom[1], map_odom[2]};
  if (nav2 && !nav2_env.attach(*node, nav2_options, cfg.has_mission ? &cfg.mission : nullptr, &error)) {
    std::fprintf(stderr, "mppi_sim: --nav2: %s\n", error.c_str());
    return 2;
  }
  if (!sim_side.attach(*node, &error) || !node->announce(&error)) {
    std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  mppi::dds::SimulatorLoopOptions lo;
  lo.rate = rate;
  lo.duration = cfg.run.duration;
  lo.free_run = free_run;
  lo.quiet = quiet;
  if (nav2) lo.on_step = [&nav2_env](double t, OdometryData* estimate) { nav2_env.on_step(t, estimate); };
  // The simulator scores the mission with the reference the controller would track (its landing leg).
  mppi::dds::SimulatorLoopResult res;
  std::vector<Metric> px4_metrics;
  if (px4) {  // docs/px4.md
    mppi::px4::VehicleLimits limits;
    if (free_run || !mppi::px4::probe_limits(*lp->dynamics, &limits, &error)) {
      std::fprintf(stderr, "mppi_sim: --px4 %s\n", free_run ? "runs in lock-step only (drop --free-run)" : error.c_str());
      return 2;
    }
    mppi::px4::SimLinkOptions po;
    po.px4_namespace = px4_ns;
    po.vehicle.offboard_loss_timeout = px4_loss_timeout;
    po.match_timeout = lockstep_timeout;
    po.step_period = 1.0 / rate;
    mppi::px4::SimLink px4_side(po, limits, logger);
    if (!px4_side.attach(*node, &error) || !node->announce(&error)) {
      std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
      return 2;
    }
    res = mppi::px4::run_px4_simulator_loop(sim, *lp->dynamics, lp->reference.get(), sim_side, px4_side, lo, logger,
                                            g_stop, &px4_metrics);
  } else {
    res = mppi::dds::run_simulator_loop(sim, *lp->dynamics, lp->reference.get(), sim_side, lo, logger, g_stop);
  }
  sim.stop();
  RunResult rr;
  rr.stop_reason = res.stop_reason;
  rr.status = classify_stop(res.stop_reason);
  if (!res.ok && run_status_ok(rr.status)) rr.status = RunStatus::kError;
  rr.ok = run_status_ok(rr.status);
  rr.iterations = res.steps;
  rr.metrics = sim.metrics();
  for (const Metric& m : res.metrics()) rr.metrics.push_back(m);
  for (const Metric& m : px4_metrics) rr.metrics.push_back(m);
  if (!out.empty()) {
    if (!write_summary((fs::path(out) / "summary.json").string(), rr, cfg.effective_json, &error))
      std::fprintf(stderr, "mppi_sim: %s\n", error.c_str());
    if (cfg.run.plots && !no_plots) mppi::apps::make_figures(out, quiet, "mppi_sim");
  }
  std::printf("stop: %s\n", rr.stop_reason.c_str());
  for (const auto& m : rr.metrics) {
    for (const char* k : {"n_collisions", "completion_percent", "time_s", "distance_m", "goals_reached", "sim_steps"})
      if (m.key == k) std::printf("%s: %g\n", k, m.value);
  }
  return run_exit_code(rr.status);  // docs/robustness.md, "Exit codes"
}
