// mppi_sim as a program: its command line and outputs, with this test as the
// controller (mppi_dds's controller half, a command writer and an odometry
// reader) or with no controller at all; run.yaml and the output folder policy.
// Loopback only; lock-step, so no assertion depends on the wall-clock rate
// (`timeout` guards a hung child).
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "common/summary_json.hpp"
#include "dds_test_util.hpp"
#include "mppi/dds/lockstep.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"

using namespace mppi_test;
using mppi::dds::ControllerLockstep;
using mppi::dds::QosSpec;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string mppi_sim(int domain, const fs::path& out, const std::string& extra) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  return "timeout -k 10 120 " + bin + "/bin/mppi_sim " + src + "/config/dds_sim.yaml --domain " +
         std::to_string(domain) + " --output " + out.string() + " --no-plots --quiet" + extra;
}

}  // namespace

TEST(MppiSim, WithoutAControllerItStopsWithAOneLineReason) {
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "mppi_sim_alone";
  fs::remove_all(out);
  Child sim(mppi_sim(98, out, " --lockstep-timeout 1"));
  ASSERT_TRUE(sim.started());
  EXPECT_EQ(sim.wait(), 6) << sim.output();  // partner_lost (docs/robustness.md, "Exit codes")
  EXPECT_TRUE(sim.output_contains("stop: error: lock-step: no command for t=0.000 s within 1 s (is the controller "
                                  "running on domain 98 with lockstep: true?)\n"))
      << sim.output();
  EXPECT_TRUE(sim.output_contains("sim_steps: 0\n")) << sim.output();
  const auto s = read_json(out / "summary.json");
  ASSERT_FALSE(s.is_null()) << sim.output();
  EXPECT_EQ(s["metrics"]["sim_lockstep_timeouts"].get<double>(), 1.0);
  EXPECT_EQ(s["metrics"]["sim_steps"].get<double>(), 0.0);
  EXPECT_GE(s["metrics"]["sim_lockstep_repeats"].get<double>(), 3.0) << "the step went out every 0.25 s";
  EXPECT_FALSE(s.value("ok", true));
  EXPECT_EQ(s.value("status", std::string()), "partner_lost");
}

TEST(MppiSim, StepsWithTheLibrarysControllerHalfAndEndsOnDuration) {
  const int domain = 99;
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "mppi_sim_steps";
  fs::remove_all(out);
  mppi::dds::NodeOptions o;
  o.domain_id = domain;
  o.node_name = "test_controller";
  std::string err;
  auto node = mppi::dds::Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  eprosima::fastdds::dds::DataWriter* cmd_w = nullptr;
  actuator_msgs::msg::dds_::Actuators_ cmd;
  ControllerLockstep* self = nullptr;
  ControllerLockstep::Timing timing;
  timing.timeout = 20.0;
  ControllerLockstep ctl(timing, nullptr, [&] {  // the I/O side, inline on this thread
    if (self->command_due(false)) cmd_w->write(&cmd);
    self->send_acknowledgement();
  });
  self = &ctl;
  ASSERT_TRUE(ctl.attach(*node, ControllerLockstep::Topics{}, true, &err)) << err;
  struct OdomIn : eprosima::fastdds::dds::DataReaderListener {
    ControllerLockstep* sync = nullptr;
    std::mutex mu;
    std::vector<double> stamps;
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      nav_msgs::msg::dds_::Odometry_ m;
      eprosima::fastdds::dds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || m.header().frame_id() != "world" || m.child_frame_id() != "base_link") continue;
        const double t = mppi::dds::from_wire(m.header().stamp()).seconds();
        {
          std::lock_guard<std::mutex> lk(mu);
          if (stamps.empty() || t > stamps.back()) stamps.push_back(t);  // repeats are dropped
        }
        sync->on_state(t);
      }
    }
    std::size_t count() {
      std::lock_guard<std::mutex> lk(mu);
      return stamps.size();
    }
  } odom_in;
  odom_in.sync = &ctl;
  ASSERT_TRUE(node->make_reader<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &odom_in, &err)) << err;
  cmd_w = node->make_writer<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{}, &err);
  ASSERT_TRUE(cmd_w) << err;
  ASSERT_TRUE(node->announce(&err)) << err;

  Child sim(mppi_sim(domain, out, " --duration 0.2 --lockstep-timeout 20"));
  ASSERT_TRUE(sim.started());
  ASSERT_TRUE(ctl.await_simulator([&] { return odom_in.count() > 0; }, cmd_w)) << sim.output();
  int commands = 0;
  for (int k = 0; k < 100 && !ctl.finished(nullptr); ++k) {
    const double t = ctl.now();
    const mppi::Stamp st = mppi::Stamp::from_seconds(t);
    cmd.header().stamp().sec(st.sec);
    cmd.header().stamp().nanosec(st.nanosec);
    cmd.velocity() = {450.0, 450.0, 450.0, 450.0};  // about hover
    cmd_w->write(&cmd);
    ++commands;
    ctl.command_sent();
    ctl.command_due(true);
    ctl.advance_to(t + 0.02);
  }
  EXPECT_EQ(sim.wait(), 0) << sim.output();
  std::string why;
  ASSERT_TRUE(ctl.finished(&why));
  EXPECT_EQ(why, "duration");
  EXPECT_TRUE(sim.output_contains("stop: duration\n")) << sim.output();
  EXPECT_TRUE(sim.output_contains("sim_steps: 11\n")) << sim.output();
  EXPECT_EQ(commands, 11);
  EXPECT_EQ(odom_in.count(), 11u) << "one odometry per step, stamped 0 .. 0.2 s";
  const auto s = read_json(out / "summary.json");
  ASSERT_FALSE(s.is_null()) << sim.output();
  EXPECT_EQ(s.value("stop_reason", std::string()), "duration");
  EXPECT_EQ(s["metrics"]["sim_commands_applied"].get<double>(), 11.0);
  EXPECT_EQ(s["metrics"]["sim_commands_rejected"].get<double>(), 0.0);
  EXPECT_EQ(s["metrics"]["sim_lockstep_timeouts"].get<double>(), 0.0);
  EXPECT_LT(s["metrics"]["sim_command_inversion_residual_max"].get<double>(), 1e-5);
  EXPECT_TRUE(fs::exists(out / "trajectory.csv"));
  ctl.detach();
}

// ---------------------------------------------------------------- provenance and output folders
TEST(MppiSim, WritesRunYamlWithTheSeedAndEveryPluginInstance) {
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "mppi_sim_manifest";
  fs::remove_all(out);
  Child sim(mppi_sim(97, out, " --lockstep-timeout 1 --seed 7"));
  ASSERT_TRUE(sim.started());
  EXPECT_EQ(sim.wait(), 6) << sim.output();  // no controller: partner_lost, run.yaml is written before the loop
  const std::string m = slurp(out / "run.yaml");
  ASSERT_FALSE(m.empty()) << sim.output();
  EXPECT_NE(m.find("\nprogram: mppi_sim\n"), std::string::npos) << m;
  EXPECT_NE(m.find("\nseed: 7\n"), std::string::npos) << m;
  EXPECT_NE(m.find("command_line: ["), std::string::npos) << m;
  EXPECT_NE(m.find("--seed, 7"), std::string::npos) << m;
  EXPECT_NE(m.find("abi: "), std::string::npos) << m;
  EXPECT_NE(m.find("\nconfig: |"), std::string::npos) << m;
  // Every instance of config/dds_sim.yaml with its library, version and a SHA-256 of it.
  for (const char* inst : {"dynamics", "sampler", "smoother", "costs.navigation", "world", "map", "reference",
                           "transport"})
    EXPECT_NE(m.find(std::string("instance: ") + inst + "\n"), std::string::npos) << inst << "\n" << m;
  const std::regex lib(
      "plugin: simulator\n    library: (/[^\n]+libmppi_transport_simulator\\.so)\n    version: [0-9.]+\n"
      "    sha256: [0-9a-f]{64}\n");
  std::smatch mt;
  ASSERT_TRUE(std::regex_search(m, mt, lib)) << m;
  EXPECT_TRUE(fs::exists(mt[1].str()));
  // summary.json's configuration holds the same seed.
  const auto s = read_json(out / "summary.json");
  ASSERT_FALSE(s.is_null()) << sim.output();
  EXPECT_EQ(s["config"]["controller"]["seed"].get<long long>(), 7);
  // mppi_run --replay takes only its own manifests.
  Child replay("timeout -k 10 60 " + std::string(MPPI_TEST_BINARY_DIR) + "/bin/mppi_run --replay " + out.string());
  ASSERT_TRUE(replay.started());
  EXPECT_EQ(replay.wait(), 2) << replay.output();
  EXPECT_EQ(replay.output(), "mppi_run: " + out.string() +
                                 "/run.yaml: written by mppi_sim, not mppi_run; run its command_line again\n");
  EXPECT_FALSE(fs::exists(out / "replay"));
}

TEST(MppiSim, RefusesAnEarlierRunsFolderUnlessForceWhichRemovesOnlyThatRunsFiles) {
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "mppi_sim_folder";
  fs::remove_all(out);
  {
    Child first(mppi_sim(96, out, " --lockstep-timeout 1 --seed 3"));
    ASSERT_TRUE(first.started());
    ASSERT_EQ(first.wait(), 6) << first.output();
  }
  ASSERT_TRUE(fs::exists(out / "run.yaml"));
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  // Files of the earlier run that the next one does not write (figures, a map), and one of the user's.
  fs::create_directories(out / "maps");
  std::ofstream(out / "top_view.png") << "png";
  std::ofstream(out / "maps" / "world.grid") << "grid";
  std::ofstream(out / "notes.txt") << "mine";
  const std::string earlier_manifest = slurp(out / "run.yaml");
  const std::string earlier_summary = slurp(out / "summary.json");

  Child refused(mppi_sim(96, out, " --lockstep-timeout 1 --seed 4"));
  ASSERT_TRUE(refused.started());
  EXPECT_EQ(refused.wait(), 2) << refused.output();
  EXPECT_EQ(refused.output(), "mppi_sim: output folder '" + out.string() +
                                  "' holds an earlier run (maps, run.yaml, summary.json, top_view.png, ... (5 in all)); "
                                  "pass --force to replace it (only the files of the earlier run are removed), or "
                                  "choose another --output\n");
  EXPECT_EQ(slurp(out / "run.yaml"), earlier_manifest) << "a refused run writes nothing";
  EXPECT_EQ(slurp(out / "summary.json"), earlier_summary);
  EXPECT_TRUE(fs::exists(out / "top_view.png"));

  Child forced(mppi_sim(96, out, " --lockstep-timeout 1 --seed 4 --force"));
  ASSERT_TRUE(forced.started());
  EXPECT_EQ(forced.wait(), 6) << forced.output();
  EXPECT_FALSE(fs::exists(out / "top_view.png")) << "the earlier run's figure is gone";
  EXPECT_FALSE(fs::exists(out / "maps")) << "the earlier run's map folder is gone";
  EXPECT_EQ(slurp(out / "notes.txt"), "mine") << "any other file stays";
  const std::string m = slurp(out / "run.yaml");
  EXPECT_NE(m.find("\nseed: 4\n"), std::string::npos) << m;
  EXPECT_NE(m.find("--force"), std::string::npos) << m;
  EXPECT_EQ(read_json(out / "summary.json")["config"]["controller"]["seed"].get<long long>(), 4);
}
