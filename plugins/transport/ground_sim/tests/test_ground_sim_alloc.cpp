// The ground simulator's per-cycle calls (advance_to, latest_state,
// send_command, report with rollouts, trajectory output included) must not
// allocate once running: a counting global operator new.
#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS  // this file emits the binary's replacement operators
#include "common/alloc_counter.hpp"

#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "ground_sim_test_util.hpp"

using namespace gsim_test;

TEST(GroundSimAllocation, ControlCyclesDoNotAllocate) {
  {  // the counter itself works
    mppi_test::AllocationScope scope;
    std::vector<double> probe(16);
    ASSERT_EQ(scope.stop(), 1);
  }
  const std::string dir = std::string(MPPI_TEST_BINARY_DIR) + "/tests/ground_sim_alloc_out";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* est : {"odometry", "truth"}) {
    Rig r;
    r.out_dir = dir;
    r.m = mission(100.0, 0.0);
    std::string err;
    ASSERT_TRUE(r.init({{"estimator", S(est)}, {"footprint", V{0.4, -0.25, 0.4, 0.25, -0.3, 0.25, -0.3, -0.25}},
                        {"slip_longitudinal", 0.05}, {"slip_noise", 0.05}, {"odometry_noise", V{0.02, 0.02}},
                        {"rollout_period", 0.0}},
                       &err))
        << err;
    std::vector<float> rollouts(4 * 11 * 3, 0.5f);
    mppi::IterationReport rep;
    rep.rollout_states = rollouts.data();
    rep.rollout_count = 4;
    rep.horizon = 10;
    rep.nx = 3;
    auto cycle = [&] {
      r.command(0.4, 0.2, r.sim.now(), 0.01);
      r.sim.advance_to(r.sim.now() + 0.05);
      const auto s = r.sim.latest_state();
      ASSERT_NE(s.x, nullptr);
      r.sim.report(rep);
      (void)r.sim.finished(nullptr);
    };
    for (int i = 0; i < 50; ++i) cycle();  // warm up (buffers, the footprint cache)
    mppi_test::AllocationScope cycles;
    for (int i = 0; i < 400; ++i) cycle();  // several buffer flushes inside
    EXPECT_EQ(cycles.stop(), 0) << "estimator " << est;
    r.sim.stop();
  }
}
