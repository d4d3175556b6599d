// The simulator's per-cycle calls (advance_to, latest_state, send_command,
// report, trajectory flushes included) must not allocate once running:
// a counting global operator new.
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "sim_test_util.hpp"

namespace {
std::atomic<long> g_allocs{0};
std::atomic<bool> g_count{false};
}  // namespace

void* operator new(std::size_t n) {
  if (g_count.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete[](p); }

namespace {

TEST(SimulatorAllocation, ControlCyclesDoNotAllocate) {
  {  // the counter itself works
    g_allocs = 0;
    g_count = true;
    std::vector<double> probe(16);
    g_count = false;
    ASSERT_EQ(g_allocs.load(), 1);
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
    g_allocs = 0;
    g_count = true;
    for (int i = 0; i < 200; ++i) g.cycle(t += 0.02, u, 0.012);  // 10 flushes inside
    g_count = false;
    EXPECT_EQ(g_allocs.load(), 0) << "estimator " << est;
    g.sim.stop();
  }
}

}  // namespace
