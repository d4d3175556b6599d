// The `global_planner` reference in a full pipeline built from YAML text: a
// `ground_world` world with a wall across the straight line from the start to
// the goal, `ground_truth` as the map, `ground_sim` as the transport. The
// pipeline builds (the planner initialises on the pipeline's map through
// on_maps_ready()), the path planned on that world's grid goes around the wall,
// and a short closed-loop run follows it to the goal without a collision.
// The shipped Ackermann dead-end scenario (hybrid_astar, enforce_path_inversion)
// runs closed loop to its goal, backing out of the corridor.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/maps_test_util.hpp"
#include "common/run_metrics.hpp"
#include "global_planner.hpp"
#include "ground_maps.hpp"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/voxel_grid.hpp"

namespace fs = std::filesystem;

namespace {

// A walled 8 m x 6 m room; a wall from the bottom edge up to y = 1.2 at x = 3
// between the start (1, -1.5) and the goal (5, -1.5): the way round is over its
// top end, through the 1.8 m gap above it.
constexpr const char* kRoom =
    "bounds: {min: [-1, -3], max: [7, 3], outside: wall}\n"
    "boxes:\n"
    "  - {center: [3, -0.9], size: [0.3, 4.2]}\n";
constexpr double kWallTop = 1.2;

std::string pipeline_yaml(const std::string& world_file) {
  return R"(
controller: {backend: cpu, rollouts: 256, horizon: 40, dt: 0.05, rate: 20, lambda: 1.0, noise_convention: paper,
             control_cost_scale: 0, tail_init: zero, threads: 1, seed: 1, reference_path_capacity: 512}
dynamics:
  plugin: diff_drive
  params: {vx_max: 0.8, vx_min: -0.3, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0, az_max: 3.5}
sampler: {plugin: gaussian, params: {sigma: [0.4, 0.9]}}
costs:
  - {name: constraint, plugin: constraint, params: {cost_weight: 4.0, vx_max: 0.8, vx_min: -0.3, wz_max: 1.9}}
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1.4}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 20, threshold_to_consider: 0.5}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5}}
  - {name: prefer_forward, plugin: prefer_forward, params: {cost_weight: 5.0, threshold_to_consider: 0.5}}
  - {name: obstacles, plugin: obstacles, params: {robot_radius: 0.2, inflation_radius: 0.6, cost_scaling_factor: 5.0}}
world:
  plugin: ground_world
  params: {source: file, file: ")" +
         world_file + R"(", resolution: 0.1}
map: {plugin: ground_truth}
transport:
  plugin: ground_sim
  params: {vx_max: 0.8, vx_min: -0.3, wz_max: 1.9, acceleration_limits: true, estimator: truth, radius: 0.2,
           end_on_collision: true}
mission: {start: [1, -1.5, 0], start_yaw: 0, goals: [[5, -1.5, 0]], goal_tolerance: 0.25, max_speed: 0.8, timeout: 40}
reference:
  plugin: global_planner
  params: {algorithm: theta_star, inflation_radius: 0.6, cost_scaling_factor: 5.0, inscribed_radius: 0.2,
           path_capacity: 512}
run: {plots: false, save_maps: false}
)";
}

struct Fixture {
  std::string world_file = maps_test::temp_path("gp_pipeline_room.yaml");
  mppi::PipelineConfig cfg;
  Fixture() {
    maps_test::write_file(world_file, kRoom);
    cfg = mppi::parse_pipeline(pipeline_yaml(world_file), "gp_pipeline.yaml");
  }
  ~Fixture() { std::remove(world_file.c_str()); }
};

// Column `name` of a CSV file with a header row.
std::vector<double> csv_column(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::string line;
  std::vector<double> out;
  if (!std::getline(in, line)) return out;
  int col = -1, i = 0;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ','); ++i)
    if (h == name) col = i;
  if (col < 0) return out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string v;
    for (int c = 0; c <= col && std::getline(ls, v, ','); ++c) {
    }
    out.push_back(std::stod(v));
  }
  return out;
}

// The world and the planner as the pipeline configures them (the same YAML
// parameters), the planner on the world's grid: its first path goes over the
// wall's top end, never through it, from the start to the goal.
TEST(GlobalPlannerPipeline, PlansAroundTheWallOnTheWorldsGrid) {
  Fixture f;
  mppi::maps::GroundWorldSource world;
  {
    mppi::ParameterDeclarer d;
    world.declare_parameters(d);
    mppi::apply_parameters(f.cfg.world, d);
  }
  mppi::InitContext ctx;
  ctx.instance = "world";
  ctx.mission = &f.cfg.mission;
  ctx.seed = 1;
  std::string err;
  ASSERT_TRUE(world.init(ctx, &err)) << err;
  mppi::VoxelGrid grid;
  world.initialize(grid);
  ASSERT_EQ(grid.geometry().size[2], 1);

  mppi::plugins::GlobalPlanner planner;
  {
    mppi::ParameterDeclarer d;
    planner.declare_parameters(d);
    mppi::apply_parameters(f.cfg.reference, d);
  }
  mppi::InitContext rctx = ctx;
  rctx.instance = "reference";
  rctx.map = &grid;
  rctx.geometry = world.geometry();
  ASSERT_TRUE(planner.init(rctx, &err)) << err;
  planner.on_maps_ready(rctx);
  mppi::ReferenceInput in;
  in.pose = mppi::Pose::from_yaw({1.0, -1.5, 0.0}, 0.0);
  const mppi::Reference& r = planner.update(in);
  ASSERT_FALSE(planner.failed()) << planner.status();
  ASSERT_GE(r.path_size, 3);
  EXPECT_NEAR(r.path[0].position[0], 1.0, 1e-9);
  EXPECT_NEAR(r.path[r.path_size - 1].position[0], 5.0, 1e-9);
  EXPECT_NEAR(r.path[r.path_size - 1].position[1], -1.5, 1e-9);
  double top = -1e9;
  for (int i = 0; i < r.path_size; ++i) {
    const double x = r.path[i].position[0], y = r.path[i].position[1];
    top = std::max(top, y);
    // The wall's cells (and the inscribed zone around them) are never on the path.
    EXPECT_FALSE(std::abs(x - 3.0) < 0.15 + 0.2 && y < kWallTop + 0.2) << "pose " << i << " (" << x << ", " << y << ")";
  }
  EXPECT_GT(top, kWallTop + 0.2);  // over the top end, clear of the robot's radius
  // Consecutive poses never cross the wall's line below its top.
  for (int i = 1; i < r.path_size; ++i) {
    const auto& a = r.path[i - 1].position;
    const auto& b = r.path[i].position;
    if ((a[0] - 3.0) * (b[0] - 3.0) < 0.0) {
      const double s = (3.0 - a[0]) / (b[0] - a[0]);
      EXPECT_GT(a[1] + s * (b[1] - a[1]), kWallTop) << "segment " << i - 1 << "-" << i << " crosses the wall";
    }
  }
}

// The whole pipeline from the YAML text: it builds (the planner's map has its
// layer when on_maps_ready() runs), and the closed loop reaches the goal round
// the wall without a collision.
TEST(GlobalPlannerPipeline, ClosedLoopReachesTheGoalRoundTheWall) {
  Fixture f;
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "global_planner_pipeline";
  fs::remove_all(out);
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = 1;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string error;
  auto exec = mppi::Executive::create(f.cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "ground_sim: mission complete");
  EXPECT_EQ(mppi_test::metric(r, "success"), 1.0);
  EXPECT_EQ(mppi_test::metric(r, "n_collisions"), 0.0);
  EXPECT_GT(mppi_test::metric(r, "min_clearance_m"), 0.0);
  // Round the wall: the straight line is 4 m, over the top and back about 7.6 m.
  EXPECT_GT(mppi_test::metric(r, "path_length_m"), 6.5);
  const std::vector<double> xs = csv_column((out / "trajectory.csv").string(), "true_x");
  const std::vector<double> ys = csv_column((out / "trajectory.csv").string(), "true_y");
  ASSERT_EQ(xs.size(), ys.size());
  ASSERT_GT(xs.size(), 10u);
  double top = -1e9;
  for (std::size_t i = 0; i < ys.size(); ++i)
    if (std::abs(xs[i] - 3.0) < 0.5) top = std::max(top, ys[i]);
  EXPECT_GT(top, kWallTop) << "the robot passed x = 3 below the wall's top end";
  EXPECT_NEAR(xs.back(), 5.0, 0.3);
  EXPECT_NEAR(ys.back(), -1.5, 0.3);
}

// config/ground_ackermann_dead_end.yaml as shipped: the car starts in a corridor narrower than
// its turning circle facing the dead end, and reaches the goal facing the other way only by
// reversing out (hybrid_astar's cusps, one path segment at a time).
TEST(GlobalPlannerPipeline, AckermannBacksOutOfTheDeadEndToAGoalFacingTheOtherWay) {
  const std::string config = std::string(MPPI_TEST_SOURCE_DIR) + "/config/ground_ackermann_dead_end.yaml";
  mppi::PipelineConfig cfg = mppi::load_pipeline(config, {"run.plots=false"});
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "global_planner_dead_end";
  fs::remove_all(out);
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = 1;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "ground_sim: mission complete");
  EXPECT_EQ(mppi_test::metric(r, "success"), 1.0);
  EXPECT_EQ(mppi_test::metric(r, "n_collisions"), 0.0);
  // Out of the 2.5 m of corridor behind the start, backwards, then forwards round to the goal.
  EXPECT_GT(mppi_test::metric(r, "reverse_distance_m"), 2.5);
  EXPECT_GT(mppi_test::metric(r, "reverse_time_share"), 0.2);
  EXPECT_LT(mppi_test::metric(r, "reverse_time_share"), 0.8);
  const std::vector<double> ths = csv_column((out / "trajectory.csv").string(), "true_theta");
  ASSERT_GT(ths.size(), 10u);
  EXPECT_NEAR(std::abs(std::remainder(ths.back() + M_PI / 2, 2 * M_PI)), 0.0, 0.35);  // facing south
}

}  // namespace
