// Closed loop: the paper's main scenario (config/forest_3d_poc.yaml:
// 3D forest, partially observable map, wind, sensor noise and estimator, +-10 % model
// error, motor lag, delayed commands) flown by MPPI at reduced K (256) and T (100) in the built-in
// simulator, in lock-step, to its first goal G1. It must arrive without a collision and
// along a sensible path; two seeds (different wind, noise and model-error draws).
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/voxel_grid.hpp"
#include "common/run_metrics.hpp"

namespace fs = std::filesystem;

namespace {

using mppi_test::metric;

class ClosedLoopFlight : public ::testing::TestWithParam<int> {};

TEST_P(ClosedLoopFlight, ReachesG1WithoutCollisionInThePartiallyObservable3DForest) {
  const int seed = GetParam();
  const std::string config = std::string(MPPI_TEST_SOURCE_DIR) + "/config/forest_3d_poc.yaml";
  const std::vector<std::string> overrides = {
      // Reduced K and T: at K 256 the config's T 150 is not reliable (seed 1 wandered for 90 s);
      // K 2700 and T 150 are the Table II runs (docs/results.md).
      "controller.rollouts=256", "controller.horizon=100", "controller.threads=2", "mission.goals=[[23, 38, 1.5]]",
      "reference.params.land=false", "mission.timeout=90", "run.plots=false"};
  mppi::PipelineConfig cfg = mppi::load_pipeline(config, overrides);
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "closed_loop" / ("s" + std::to_string(seed));
  fs::remove_all(out);
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = seed;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "mission complete");
  EXPECT_EQ(metric(r, "n_collisions"), 0.0);
  EXPECT_EQ(metric(r, "goals_reached"), 1.0);
  EXPECT_DOUBLE_EQ(metric(r, "completion_percent"), 100.0);
  // From (0, 0, 1) to within 1 m of (23, 38, 1.5): 44.4 m in a straight line.
  const double straight = std::sqrt(23.0 * 23.0 + 38.0 * 38.0 + 0.25) - 1.0;
  const double d = metric(r, "distance_m");
  EXPECT_GT(d, straight * 0.98);
  EXPECT_LT(d, straight * 1.4) << "a detour of more than 40 %";
  EXPECT_LT(metric(r, "time_s"), 80.0);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  // The discovered map over time: periodic snapshots (written by the writer
  // thread from a copy the control thread made) and the final map; the
  // partially observable map only gains known cells.
  int snapshots = 0;
  for (const auto& e : fs::directory_iterator(out / "maps"))
    if (e.path().filename().string().rfind("map_0", 0) == 0) ++snapshots;
  EXPECT_GE(snapshots, 3);
  mppi::VoxelGrid first, last;
  ASSERT_TRUE(mppi::VoxelGrid::load((out / "maps" / "map_0000.grid").string(), &first, &error)) << error;
  ASSERT_TRUE(mppi::VoxelGrid::load((out / "maps" / "map_final.grid").string(), &last, &error)) << error;
  EXPECT_TRUE(first.geometry() == last.geometry());
  EXPECT_LT(last.count(mppi::Cell::kUnknown), first.count(mppi::Cell::kUnknown));
  EXPECT_GT(last.count(mppi::Cell::kOccupied), 0u);
}

INSTANTIATE_TEST_SUITE_P(Seeds, ClosedLoopFlight, ::testing::Values(1, 2));

}  // namespace
