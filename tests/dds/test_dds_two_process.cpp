// The controller (mppi_run with the dds transport, lock-step) and mppi_sim in
// two processes over loopback DDS fly the paper's main scenario (3D forest,
// partially observable, wind, sensor noise, model error: config/forest_3d_poc.yaml,
// the config that flies, see docs/results.md) to its first goal G1 with reduced
// K (512; T stays 100). Lock-step makes the run independent of the machine's
// speed: no assertion depends on wall-clock time (the `timeout` wrappers are
// only a safety net against a hung child). Asserted from mppi_sim's
// summary.json: G1 reached, no collision, a plausible flown distance; from the
// controller's: no failsafe after the start, nothing dropped. The same pipeline
// in one process (mppi_run with the simulator transport, same YAML, same seed)
// must fly the same trajectory for the first seconds.
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/summary_json.hpp"
#include "dds_test_util.hpp"

using namespace mppi_test;
namespace fs = std::filesystem;

namespace {

/// The numeric columns of a CSV file with a header, by column name.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return -1;
  }
};
Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream f(p);
  std::string line, cell;
  if (!std::getline(f, line)) return c;
  for (std::stringstream ss(line); std::getline(ss, cell, ',');) c.header.push_back(cell);
  while (std::getline(f, line)) {
    std::vector<double> r;
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) r.push_back(std::atof(cell.c_str()));
    if (r.size() == c.header.size()) c.rows.push_back(std::move(r));
  }
  return c;
}

/// A 3-vector from the effective configuration in summary.json (NaNs if absent).
std::array<double, 3> vec3(const nlohmann::json& j) {
  std::array<double, 3> v{NAN, NAN, NAN};
  if (j.is_array() && j.size() == 3)
    for (int i = 0; i < 3; ++i) v[i] = j[i].get<double>();
  return v;
}
}  // namespace

TEST(DdsTwoProcess, ControllerAndSimulatorFlyToG1) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "dds_two_process";
  fs::remove_all(out);
  const std::string domain = "81";
  const std::string config = " " + src + "/config/forest_3d_poc.yaml";
  // The real mission, G1 only, no landing; mission.timeout bounds the simulated time.
  const std::string common = " --no-plots --quiet --set 'mission.goals=[[23, 38, 1.5]]' --set reference.params.land=false"
                             " --set mission.timeout=120 --set controller.rollouts=512 --set controller.horizon=100";
  // Safety net only (a hung child must not hang ctest): far above the ~10-30 s it takes.
  const std::string guard = "timeout -k 10 400 ";
  // Two processes over DDS (127.0.0.1 only: mppi_sim's default, the transport's loopback_only).
  Child sim(guard + bin + "/bin/mppi_sim" + config + " --domain " + domain + " --output " + (out / "sim").string() +
            " --lockstep-timeout 60" + common);
  Child ctl(guard + bin + "/bin/mppi_run" + config + " --output " + (out / "ctl").string() + common +
            " --set 'transport={plugin: dds, params: {domain_id: " + domain +
            ", lockstep: true, loopback_only: true, command_type: actuators}}'");
  ASSERT_TRUE(sim.started() && ctl.started());
  const int sim_rc = sim.wait();
  const int ctl_rc = ctl.wait();
  EXPECT_EQ(sim_rc, 0) << "mppi_sim:\n" << sim.output();
  EXPECT_EQ(ctl_rc, 0) << "mppi_run:\n" << ctl.output();

  const auto s = read_json(out / "sim" / "summary.json");
  const auto c = read_json(out / "ctl" / "summary.json");
  ASSERT_FALSE(s.is_null()) << "mppi_sim wrote no summary.json\n" << sim.output();
  ASSERT_FALSE(c.is_null()) << "mppi_run (dds) wrote no summary.json\n" << ctl.output();

  // Start, G1 and the goal tolerance as mppi_sim ran them (its effective configuration).
  ASSERT_TRUE(s.contains("config") && s["config"].contains("mission")) << s.dump(1);
  const auto& mission = s["config"]["mission"];
  const std::array<double, 3> start = vec3(mission.value("start", nlohmann::json()));
  const std::array<double, 3> g1 = vec3(mission.value("goals", nlohmann::json::array({nullptr}))[0]);
  const double tolerance = mission.value("goal_tolerance", NAN);
  ASSERT_TRUE(std::isfinite(start[0] + g1[0] + tolerance)) << mission.dump();
  EXPECT_EQ(g1, (std::array<double, 3>{23.0, 38.0, 1.5}));  // the paper's G1

  // The mission: G1 reached, without a collision.
  EXPECT_EQ(s.value("stop_reason", std::string()), "mission complete") << s.dump(1);
  EXPECT_GE(num(s, "goals_reached"), 1.0) << s.dump(1);
  EXPECT_EQ(num(s, "n_collisions"), 0.0) << s.dump(1);
  // Flown distance (true trajectory) plausible: at least 0.9 of the straight line
  // start -> G1 (the goal counts as reached goal_tolerance out), and not a wandering flight.
  const double straight = std::hypot(g1[0] - start[0], g1[1] - start[1], g1[2] - start[2]);
  const double flown = num(s, "distance_m");
  EXPECT_GT(flown, 0.9 * straight) << s.dump(1);
  EXPECT_LT(flown, 2.5 * straight) << s.dump(1);
  // ... and the summary's distance is the one of the trajectory the simulator wrote.
  const Csv traj = read_csv(out / "sim" / "trajectory.csv");
  ASSERT_GT(traj.rows.size(), 100u);
  const int tx = traj.col("true_x"), ty = traj.col("true_y"), tz = traj.col("true_z"), tt = traj.col("t");
  ASSERT_TRUE(tx >= 0 && ty >= 0 && tz >= 0 && tt >= 0);
  double path = 0.0;
  for (std::size_t i = 1; i < traj.rows.size(); ++i) {
    const auto &a = traj.rows[i - 1], &b = traj.rows[i];
    path += std::hypot(b[tx] - a[tx], b[ty] - a[ty], b[tz] - a[tz]);
  }
  EXPECT_NEAR(path, flown, 0.01 * flown);
  const auto& first = traj.rows.front();
  EXPECT_NEAR(std::hypot(first[tx] - start[0], first[ty] - start[1], first[tz] - start[2]), 0.0, 1e-3);
  const auto& last = traj.rows.back();
  // The mission judges the estimate (GPS noise 0.05 m): the truth may be a little further out.
  EXPECT_LT(std::hypot(last[tx] - g1[0], last[ty] - g1[1], last[tz] - g1[2]), tolerance + 0.25)
      << "ends at " << last[tx] << ", " << last[ty] << ", " << last[tz];

  // Lock-step held: every step had its command, none was refused, no timeout.
  const double steps = num(s, "sim_steps");
  EXPECT_GT(steps, 500.0) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_applied"), steps) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0);
  EXPECT_EQ(num(s, "sim_lockstep_timeouts"), 0.0);
  EXPECT_LT(num(s, "sim_command_inversion_residual_max"), 1e-5);
  // The controller: every state accepted, none dropped, one iteration per step.
  EXPECT_EQ(num(c, "dds_odom_accepted"), steps) << c.dump(1);
  EXPECT_EQ(num(c, "iterations"), steps) << c.dump(1);
  EXPECT_EQ(num(c, "dds_dropped_nan") + num(c, "dds_dropped_frame") + num(c, "dds_dropped_size") +
                num(c, "dds_dropped_out_of_order") + num(c, "dds_dropped_conversion"),
            0.0)
      << c.dump(1);
  // No failsafe after the start: in the controller's per-cycle timing.csv no
  // cycle is in failsafe once the first state has been used, and the summary
  // counts at most the start-up engagement (measured: none at all).
  EXPECT_LE(num(c, "failsafe_engagements"), 1.0) << c.dump(1);
  EXPECT_EQ(num(c, "timing_rows_dropped"), 0.0);
  const Csv timing = read_csv(out / "ctl" / "timing.csv");
  ASSERT_EQ(static_cast<double>(timing.rows.size()), num(c, "iterations"));
  const int fs_col = timing.col("failsafe");
  ASSERT_GE(fs_col, 0);
  bool started = false;
  int failsafe_after_start = 0;
  for (const auto& r : timing.rows) {
    if (r[fs_col] == 0.0) started = true;
    else if (started) ++failsafe_after_start;
  }
  EXPECT_TRUE(started);
  EXPECT_EQ(failsafe_after_start, 0);
  std::printf("two-process flight to G1: %s, %.0f steps (%.2f s simulated), %.2f m flown (straight line %.2f m), "
              "%g collisions, controller wall time %.2f s, failsafe engagements %g\n",
              s.value("stop_reason", std::string("?")).c_str(), steps, num(s, "time_s"), flown, straight,
              num(s, "n_collisions"), num(c, "wall_time_s"), num(c, "failsafe_engagements"));

  // The same pipeline in one process (the simulator plugin driven by the
  // executive) flies the same trajectory: the only differences are the float
  // round trips through the messages. MPPI is chaotic, so small differences
  // grow after a while (measured: 1e-5 m for 6 s, then one sample decides
  // differently and the paths part at about 7 s): compare the first 4 s.
  const double window = 4.0;
  Child ref(guard + bin + "/bin/mppi_run" + config + " --output " + (out / "ref").string() + common +
            " --duration 4.5");
  ASSERT_EQ(ref.wait(), 0) << ref.output();
  const Csv in_process = read_csv(out / "ref" / "trajectory.csv");
  ASSERT_EQ(in_process.header, traj.header);
  ASSERT_GT(in_process.rows.size(), 200u);
  double worst = 0.0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < std::min(traj.rows.size(), in_process.rows.size()); ++i) {
    const auto &a = traj.rows[i], &b = in_process.rows[i];
    if (a[tt] > window + 1e-9) break;
    ASSERT_NEAR(a[tt], b[tt], 1e-6) << "row " << i;
    worst = std::max(worst, std::hypot(a[tx] - b[tx], a[ty] - b[ty], a[tz] - b[tz]));
    ++compared;
  }
  EXPECT_EQ(compared, 201u);
  EXPECT_LT(worst, 0.01) << "DDS and in-process trajectories differ by " << worst << " m within " << window << " s";
  std::printf("two-process vs in-process: worst position difference %.6f m over the first %zu steps\n", worst,
              compared);
}
