// The failsafe with the executive and the dds transport in lock-step: this
// test plays the simulator (clock + odometry each step, waiting for the
// command of that step), withholds the odometry for 0.6 s of simulated time
// and checks that the executive engages the failsafe (hover command) and
// releases it when the state comes back. Simulated time: no wall-clock rate
// matters (a withheld state costs lockstep_state_grace of wall time per step).
#include <thread>

#include "dds_test_util.hpp"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "common/run_metrics.hpp"

using namespace mppi_test;

namespace {

const char* kConfig = R"(
controller: {rollouts: 64, horizon: 20, dt: 0.02, rate: 50, threads: 1, state_timeout: 0.1, failsafe: hover}
dynamics: {plugin: quadrotor}
sampler: {plugin: gaussian, params: {sigma: [1.58, 0.07, 0.07, 0.07]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: quadratic_goal, params: {q: [1, 1, 1, 0, 0, 0, 0.1, 0.1, 0.1, 0, 0, 0], reference_dims: 3}}
transport:
  plugin: dds
  params: {domain_id: 91, lockstep: true, lockstep_state_grace: 0.05, lockstep_timeout: 20, wait_for_state: 10}
mission: {start: [0, 0, 1], goals: [[1, 0, 1]], timeout: 100}
reference: {plugin: goal_sequence, params: {land: false}}
run: {duration: 3.0, plots: false, save_maps: false}
)";

}  // namespace

TEST(DdsFailsafe, EngagesWithoutStateAndReleasesWhenItReturns) {
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::parse_pipeline(kConfig, "failsafe.yaml");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  LockstepPeer sim(91);
  ASSERT_TRUE(sim.ok()) << sim.error;
  std::string err;

  mppi::ExecutiveOptions eo;
  eo.handle_signals = false;
  eo.quiet = true;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  mppi::RunResult result;
  std::thread runner([&] { result = exec->run(); });

  ASSERT_TRUE(wait_until([&] { return sim.matched(); }));
  const double period = 0.02;
  const int steps = 150, gap_begin = 50, gap_end = 80;  // no odometry for 0.6 s
  int answered = 0;
  for (int k = 0; k < steps; ++k)
    if (sim.step(10.0 + k * period, k < gap_begin || k >= gap_end)) ++answered;
  sim.tick(10.0 + steps * period);  // one more tick: the executive sees its duration elapse and ends the run
  runner.join();
  EXPECT_TRUE(result.ok) << result.error << " / " << result.stop_reason;
  const double engaged = metric(result, "failsafe_engagements"), cycles = metric(result, "failsafe_cycles");
  EXPECT_EQ(engaged, 1.0) << "the failsafe must engage exactly once for one gap";
  // 0.6 s gap with a 0.1 s timeout: about 25 failsafe cycles, and it released (the run went on nominally).
  EXPECT_GE(cycles, 20.0);
  EXPECT_LE(cycles, 32.0);
  EXPECT_EQ(answered, steps) << "every step got its command (hover during the failsafe)";
  // During the failsafe the command is the hover input: equal rotor speeds, the same every step.
  const auto a = sim.commands.at(10.0 + 70 * period);
  const auto b = sim.commands.at(10.0 + 75 * period);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a, b);
  EXPECT_NEAR(a[0], a[1], 1e-6);
  EXPECT_NEAR(a[0], a[2], 1e-6);
  EXPECT_GT(a[0], 300.0);  // hover is about 450 rad/s
}
