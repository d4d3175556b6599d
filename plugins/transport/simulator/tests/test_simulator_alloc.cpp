// The simulator's per-cycle calls (advance_to, latest_state, send_command,
// report, trajectory flushes included) must not allocate once running:
// a counting global operator new.
#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS  // this file emits the binary's replacement operators
#include "common/alloc_counter.hpp"

#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "sim_test_util.hpp"

namespace {

TEST(SimulatorAllocation, ControlCyclesDoNotAllocate) {
  {  // the counter itself works
    mppi_test::AllocationScope scope;
    std::vector<double> probe(16);
    ASSERT_EQ(scope.stop(), 1);
  }
  const std::string dir = std::string(MPPI_TEST_BINARY_DIR) + "/tests/sim_alloc_out";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* est : {"filter", "truth"}) {
    simtest::Rig g;  // wind, noise and model error on
    g.out_dir = dir;
    g.set("estimator", std::string(est));
    g.set("flush_rows", 20);
    g.init(9);
    float u[4];
    g.dyn.nominal_control(u);
    double t = 0;
    for (int i = 0; i < 50; ++i) g.cycle(t += 0.02, u, 0.012);  // warm up (first flushes)
    mppi_test::AllocationScope cycles;
    for (int i = 0; i < 200; ++i) g.cycle(t += 0.02, u, 0.012);  // 10 flushes inside
    EXPECT_EQ(cycles.stop(), 0) << "estimator " << est;
    g.sim.stop();
  }
}

}  // namespace
