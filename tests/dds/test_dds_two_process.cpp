// The controller (mppi_run with the dds transport, lock-step) and mppi_sim in
// two processes fly a short mission to G1 over loopback DDS. Reduced K and T;
// lock-step, so the result does not depend on how fast this machine is.
#include <filesystem>
#include <fstream>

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
}  // namespace

TEST(DdsTwoProcess, ControllerAndSimulatorFlyToG1) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "dds_two_process";
  fs::remove_all(out);
  const std::string domain = "81";
  const std::string mission =
      " --set 'mission.goals=[[23, 38, 1.5]]' --set mission.land=false --set mission.timeout=120";
  Child sim(bin + "/bin/mppi_sim " + src + "/config/dds_sim.yaml --domain " + domain + " --output " +
            (out / "sim").string() + " --no-plots --quiet --lockstep-timeout 60" + mission);
  Child ctl(bin + "/bin/mppi_run " + src + "/config/dds_controller.yaml --output " + (out / "ctl").string() +
            " --no-plots --quiet --set transport.params.domain_id=" + domain +
            " --set controller.rollouts=512 --set controller.horizon=100" + mission);
  ASSERT_TRUE(sim.started() && ctl.started());
  const int sim_rc = sim.wait();
  const int ctl_rc = ctl.wait();
  EXPECT_EQ(sim_rc, 0) << "mppi_sim:\n" << sim.output();
  EXPECT_EQ(ctl_rc, 0) << "mppi_run:\n" << ctl.output();
  const auto s = read_json(out / "sim" / "summary.json");
  ASSERT_FALSE(s.is_null()) << "mppi_sim wrote no summary.json\n" << sim.output();
  EXPECT_EQ(s.value("stop_reason", std::string()), "mission complete") << s.dump(1);
  EXPECT_EQ(num(s, "n_collisions"), 0.0) << s.dump(1);
  EXPECT_GE(num(s, "goals_reached"), 1.0) << s.dump(1);
  EXPECT_GT(num(s, "sim_commands_applied"), 100.0) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0) << s.dump(1);
  EXPECT_TRUE(fs::exists(out / "sim" / "trajectory.csv"));
  const auto c = read_json(out / "ctl" / "summary.json");
  ASSERT_FALSE(c.is_null()) << "mppi_run wrote no summary.json\n" << ctl.output();
  EXPECT_GT(num(c, "dds_odom_accepted"), 100.0) << c.dump(1);
  EXPECT_EQ(num(c, "dds_dropped_nan") + num(c, "dds_dropped_frame") + num(c, "dds_dropped_out_of_order"), 0.0)
      << c.dump(1);
}
