// The controller (mppi_run with the dds transport, lock-step) and mppi_sim in
// two processes fly towards G1 over loopback DDS (reduced K and T, 10 s). Lock-step
// makes the run independent of the machine's speed, so it can be compared with
// the same pipeline run in one process (mppi_run with the simulator transport,
// same YAML, same seed): the two trajectories must agree, and so must the
// outcome (goals reached, collisions). Every step must have had its command.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "dds_test_util.hpp"

using namespace mppi_test;
namespace fs = std::filesystem;

namespace {
nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) return {};
  try {
    return nlohmann::json::parse(f);
  } catch (...) {
    return {};
  }
}
double num(const nlohmann::json& j, const char* key) {
  if (j.contains(key) && j[key].is_number()) return j[key].get<double>();
  if (j.contains("metrics") && j["metrics"].contains(key)) return j["metrics"][key].get<double>();
  return -1;
}
/// trajectory.csv rows: t, true x y z ...
std::vector<std::array<double, 4>> read_xyz(const fs::path& p) {
  std::vector<std::array<double, 4>> rows;
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::array<double, 4> r{};
    char comma;
    ss >> r[0] >> comma >> r[1] >> comma >> r[2] >> comma >> r[3];
    if (ss) rows.push_back(r);
  }
  return rows;
}
}  // namespace

TEST(DdsTwoProcess, ControllerAndSimulatorFlyTowardsG1LikeTheInProcessRun) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "dds_two_process";
  fs::remove_all(out);
  const std::string domain = "81";
  const std::string common = " --no-plots --quiet --set 'mission.goals=[[23, 38, 1.5]]' --set mission.land=false"
                             " --set controller.rollouts=256 --set controller.horizon=60";
  const std::string duration = " --duration 10";
  // The same pipeline in one process (the simulator plugin driven by the executive).
  Child ref(bin + "/bin/mppi_run " + src + "/config/dds_sim.yaml --output " + (out / "ref").string() + common +
            duration);
  ASSERT_EQ(ref.wait(), 0) << ref.output();
  // Two processes over DDS.
  Child sim(bin + "/bin/mppi_sim " + src + "/config/dds_sim.yaml --domain " + domain + " --output " +
            (out / "sim").string() + " --lockstep-timeout 60" + common + duration);
  Child ctl(bin + "/bin/mppi_run " + src + "/config/dds_controller.yaml --output " + (out / "ctl").string() +
            " --set transport.params.domain_id=" + domain + common);
  ASSERT_TRUE(sim.started() && ctl.started());
  const int sim_rc = sim.wait();
  const int ctl_rc = ctl.wait();
  EXPECT_EQ(sim_rc, 0) << "mppi_sim:\n" << sim.output();
  EXPECT_EQ(ctl_rc, 0) << "mppi_run:\n" << ctl.output();

  const auto s = read_json(out / "sim" / "summary.json");
  const auto r = read_json(out / "ref" / "summary.json");
  const auto c = read_json(out / "ctl" / "summary.json");
  ASSERT_FALSE(s.is_null()) << "mppi_sim wrote no summary.json\n" << sim.output();
  ASSERT_FALSE(r.is_null()) << "the in-process run wrote no summary.json\n" << ref.output();
  ASSERT_FALSE(c.is_null()) << "mppi_run (dds) wrote no summary.json\n" << ctl.output();
  // Lock-step held: every step had its command, none was refused, no timeout.
  EXPECT_EQ(num(s, "sim_steps"), 501.0) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_applied"), num(s, "sim_steps")) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0);
  EXPECT_EQ(num(s, "sim_lockstep_timeouts"), 0.0);
  EXPECT_LT(num(s, "sim_command_inversion_residual_max"), 1e-5);
  EXPECT_GE(num(c, "dds_odom_accepted"), 500.0) << c.dump(1);
  EXPECT_EQ(num(c, "dds_dropped_nan") + num(c, "dds_dropped_frame") + num(c, "dds_dropped_out_of_order") +
                num(c, "dds_dropped_conversion"),
            0.0)
      << c.dump(1);
  EXPECT_EQ(num(c, "failsafe_engagements"), 0.0);
  EXPECT_EQ(num(s, "n_collisions"), num(r, "n_collisions"));
  // The trajectories agree (the only differences are float round trips through
  // the messages); MPPI is chaotic, so small differences grow after a while:
  // compare the first 8 s.
  const auto a = read_xyz(out / "sim" / "trajectory.csv");
  const auto b = read_xyz(out / "ref" / "trajectory.csv");
  ASSERT_GT(a.size(), 450u);
  ASSERT_GT(b.size(), 450u);
  double worst = 0.0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()) && a[i][0] <= 8.0 + 1e-9; ++i, ++compared) {
    ASSERT_NEAR(a[i][0], b[i][0], 1e-6) << "row " << i;
    worst = std::max(worst, std::hypot(a[i][1] - b[i][1], a[i][2] - b[i][2], a[i][3] - b[i][3]));
  }
  EXPECT_EQ(compared, 401u);
  EXPECT_LT(worst, 0.01) << "DDS and in-process trajectories differ by " << worst << " m within 8 s";
  // And it flew: towards G1, from the start (0, 0, 1).
  const auto& end = a[400];
  const double d0 = std::hypot(23.0, 38.0, 0.5), d1 = std::hypot(23.0 - end[1], 38.0 - end[2], 1.5 - end[3]);
  EXPECT_LT(d1, d0 - 3.0) << "no progress towards G1: " << end[1] << ", " << end[2] << ", " << end[3];
  std::printf("two-process vs in-process: worst position difference %.6f m over the first %zu steps\n", worst, compared);
}
