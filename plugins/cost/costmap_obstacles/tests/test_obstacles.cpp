// The `obstacles` cost: Nav2 ObstaclesCritic values on known costmaps (lethal
// cell, inflated band, near-goal suppression, cost_power, off the map, the
// lethal threshold, footprint vs point), the incremental costmap against a
// rebuild, the MPPI comparison task's costmap and configs, and the task in
// closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/registry_options.hpp"
#include "mppi/config.hpp"
#include "mppi/costmap2d/inflation.hpp"
#include "mppi/executive.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"
#include "obstacles_test_util.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using obstacles_test::Batch;
using obstacles_test::flat_map;
using obstacles_test::lane_sums;
using obstacles_test::make_cost;
using obstacles_test::Params;
using obstacles_test::PlanarModel;
using obstacles_test::step_costs;
namespace fs = std::filesystem;

const std::string kSource = MPPI_TEST_SOURCE_DIR;

// Nav2's ObstaclesCritic per-point term, written out independently of the plugin.
struct Nav2Terms {
  double s, r, margin, infl, critical, repulsion, trajectory;
  int T;
  double distance(int c, bool footprint) const {
    double d = (s * r - std::log(static_cast<double>(c)) + std::log(253.0)) / s;
    return footprint ? d : d - r;
  }
  double term(int c, bool footprint, bool near_goal) const {
    const double d = distance(c, footprint);
    double a = 0.0;
    if (d < margin) a += critical * (margin - d);
    if (!near_goal) a += repulsion * (infl - d) / T;
    if (d < infl) a += trajectory * (infl - d);
    return a;
  }
};

struct PointSetup {
  PlanarModel model;
  VoxelGrid map = flat_map(40, 40, 0.1);
  Reference ref;
  InitContext ctx;
  Params params = {{"inflation_radius", 0.5},     {"cost_scaling_factor", 5.0}, {"inscribed_radius", 0.1},
                   {"circumscribed_radius", 0.2}, {"critical_weight", 20.0},    {"collision_margin_distance", 0.3},
                   {"repulsion_weight", 1.5},     {"trajectory_weight", 2.0},   {"collision_cost", 1000.0},
                   {"near_goal_distance", 0.5}};
  Nav2Terms nav2{5.0, 0.1, 0.3, 0.5, 20.0, 1.5, 2.0, 5};
  PointSetup() {
    map.set(20, 20, 0, Cell::kOccupied);  // centre (2.05, 2.05)
    ref.goal = Pose::from_yaw({3.9, 3.9, 0.0}, 0.0);
    ctx.dynamics = &model;
    ctx.map = &map;
    ctx.horizon = 5;
    ctx.dt = 0.1;
    ctx.reference = &ref;
  }
  // The inflated value of cell (ix, 20): Nav2's computeCost of the exact distance.
  std::uint8_t band(int ix) const {
    costmap2d::InflationParams p;
    p.inflation_radius = 0.5;
    p.cost_scaling_factor = 5.0;
    p.inscribed_radius = 0.1;
    return costmap2d::inflation_cost(std::abs(ix - 20), 0.1, p);
  }
};

TEST(ObstaclesCost, LethalCellIsACollisionWithTheCollisionCostAtItsStepAndTheBandScoresNav2sTerms) {
  PointSetup s;
  std::string err;
  auto c = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c) << err;
  EXPECT_EQ(c->costmap().at(20, 20), costmap2d::LETHAL_OBSTACLE);
  EXPECT_EQ(c->costmap().at(21, 20), costmap2d::INSCRIBED_INFLATED_OBSTACLE);
  const int v23 = s.band(23);
  ASSERT_GT(v23, 0);
  ASSERT_LT(v23, 253);
  EXPECT_EQ(c->costmap().at(23, 20), v23);

  Batch b(5, 4);
  b.lane(0, 0.25f, 0.25f, 0.f);  // free
  b.lane(1, 2.35f, 2.05f, 0.f);  // the band, cell (23, 20)
  b.lane(2, 2.35f, 2.05f, 0.f);
  b.pose(2, 2, 2.05f, 2.05f, 0.f);  // step 2 on the lethal cell
  b.lane(3, 2.15f, 2.05f, 0.f);     // inscribed: a collision without a footprint
  const std::vector<float> out = step_costs(*c, b);
  const auto at = [&](int t, int l) { return out[static_cast<std::size_t>(t) * 4 + l]; };
  const double band = s.nav2.term(v23, false, false);
  EXPECT_GT(band, 1.0);
  for (int t = 0; t < 5; ++t) {
    EXPECT_EQ(at(t, 0), 0.f);
    EXPECT_NEAR(at(t, 1), band, 1e-4 * band) << "step " << t;
    EXPECT_EQ(at(t, 2), t == 2 ? 20.f * 1000.f : 0.f) << "step " << t;
    EXPECT_EQ(at(t, 3), t == 0 ? 20.f * 1000.f : 0.f) << "step " << t;
  }
  // The distance read back from the value is the cell's distance less the inscribed radius (to the
  // value's truncation).
  EXPECT_NEAR(s.nav2.distance(v23, false), 0.3 - 0.1, 0.005);
}

TEST(ObstaclesCost, NearTheGoalTheRepulsionIsOffTheOtherTermsStay) {
  PointSetup s;
  s.ref.goal = Pose::from_yaw({2.35, 2.35, 0.0}, 0.0);  // 0.3 m from the rollouts' first pose
  std::string err;
  auto c = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c) << err;
  Batch b(5, 2);
  b.lane(0, 2.35f, 2.05f, 0.f);
  b.lane(1, 2.35f, 2.05f, 0.f);
  b.pose(0, 1, 2.35f, 1.45f, 0.f);  // first pose 0.9 m from the goal: away from it
  const std::vector<double> sum = lane_sums(*c, b);
  const int v = s.band(23);
  EXPECT_NEAR(sum[0], 5 * s.nav2.term(v, false, true), 1e-4 * sum[0]);
  EXPECT_NEAR(sum[1], 4 * s.nav2.term(v, false, false), 1e-4 * sum[1]);  // step 0 is free (cell (23, 14))
  EXPECT_LT(s.nav2.term(v, false, true), s.nav2.term(v, false, false));

  // The vehicle's position from the provider, when it declares one, decides for every rollout.
  s.ctx.reference_extensions = {"vehicle_x", "vehicle_y"};
  s.ref.extension[0] = 2.35f;
  s.ref.extension[1] = 1.45f;
  auto c2 = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c2) << err;
  const std::vector<double> sum2 = lane_sums(*c2, b);
  EXPECT_NEAR(sum2[0], 5 * s.nav2.term(v, false, false), 1e-4 * sum2[0]);
}

TEST(ObstaclesCost, CostPowerRaisesTheRolloutsSumAndTheStepsStillSumToTheScore) {
  PointSetup s;
  s.params["cost_power"] = std::int64_t{2};
  std::string err;
  auto c = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c) << err;
  Batch b(5, 2);
  b.lane(0, 2.35f, 2.05f, 0.f);
  b.lane(1, 2.35f, 2.05f, 0.f);
  b.pose(4, 1, 2.05f, 2.05f, 0.f);
  const std::vector<double> sum = lane_sums(*c, b);
  const double a = 5 * s.nav2.term(s.band(23), false, false);
  EXPECT_NEAR(sum[0], a * a, 1e-4 * a * a);
  EXPECT_NEAR(sum[1], 20000.0 * 20000.0, 1.0);  // (critical_weight * collision_cost)^2
}

TEST(ObstaclesCost, OffTheMapIsACollisionUnlessUnknownSpaceIsTracked) {
  PointSetup s;
  std::string err;
  auto c = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c) << err;
  Batch b(5, 1);
  b.lane(0, 0.5f, 0.5f, 0.f);
  b.pose(3, 0, -1.f, 0.5f, 0.f);
  EXPECT_EQ(lane_sums(*c, b)[0], 20000.0);
  s.params["track_unknown_space"] = true;
  auto c2 = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(c2) << err;
  const double v = lane_sums(*c2, b)[0];
  EXPECT_NEAR(v, s.nav2.term(255, false, false), 1e-4);
  EXPECT_LT(v, 100.0);
}

TEST(ObstaclesCost, FootprintCollidesWherethePointDoesNotAndScoresItsEdgesMaximum) {
  PointSetup s;
  s.params.erase("inscribed_radius");
  s.params.erase("circumscribed_radius");
  s.params["consider_footprint"] = true;
  s.params["footprint"] = Matrix{{0.3, 0.1}, {0.3, -0.1}, {-0.3, -0.1}, {-0.3, 0.1}};
  std::string err;
  auto fp = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(fp) << err;
  EXPECT_NEAR(fp->inscribed_radius(), 0.1, 1e-9);
  EXPECT_NEAR(fp->circumscribed_radius(), std::sqrt(0.1), 1e-9);
  s.params["consider_footprint"] = false;
  auto pt = make_cost(s.params, s.ctx, &err);
  ASSERT_TRUE(pt) << err;

  // The robot's centre in cell (23, 20), 0.3 m from the lethal cell: heading 0 puts the rear edge
  // (x = 2.05) across the lethal cell; heading pi/2 keeps the footprint within cells 22..24.
  Batch b(5, 2);
  b.lane(0, 2.35f, 2.05f, 0.f);
  b.lane(1, 2.35f, 2.05f, 1.5707963f);
  const std::vector<double> f = lane_sums(*fp, b), p = lane_sums(*pt, b);
  const int v23 = s.band(23), v22 = s.band(22);
  Nav2Terms t = s.nav2;
  ASSERT_GE(v23, static_cast<int>(fp->params().possible_collision_cost));  // the footprint is checked here
  EXPECT_EQ(f[0], 20000.0);
  EXPECT_NEAR(p[0], 5 * t.term(v23, false, false), 1e-4 * p[0]);
  EXPECT_NEAR(f[1], 5 * t.term(v22, true, false), 1e-4 * f[1]);
  EXPECT_NEAR(p[1], p[0], 1e-6 * p[0]);
}

// Nav2's CostCritic (plugin cost_critic): every trajectory_point_step-th pose; its centre value, or
// critical_cost from near_collision_cost on, or collision_cost on a collision; times cost_weight / 254
// over the poses scored.
TEST(CostCritic, ScoresCellValuesCriticalCostAndCollisionsOnTheStridedPoses) {
  PointSetup s;
  Params p = {{"inflation_radius", 0.5},     {"cost_scaling_factor", 5.0}, {"inscribed_radius", 0.1},
              {"cost_weight", 3.81},         {"critical_cost", 300.0},     {"near_collision_cost", 150.0},
              {"collision_cost", 1000000.0}, {"trajectory_point_step", 2}, {"near_goal_distance", 0.5}};
  p["trajectory_point_step"] = std::int64_t{2};
  auto c = std::make_unique<CostCriticCost>();
  {
    ParameterDeclarer d;
    c->declare_parameters(d);
    for (const auto& sp : d.specs())
      if (!sp->required) sp->assign(sp->default_value);
    for (const auto& [k, v] : p) {
      const ParamSpec* sp = d.find(k);
      ASSERT_NE(sp, nullptr) << k;
      sp->assign(v);
    }
    EXPECT_EQ(d.find("repulsion_weight"), nullptr) << "an ObstaclesCritic parameter";
    std::string err;
    s.ctx.instance = "costs.cost";
    ASSERT_TRUE(c->init(s.ctx, &err)) << err;
  }
  const int v23 = s.band(23), v22 = s.band(22);
  ASSERT_LT(v23, 150);
  ASSERT_GE(v22, 150);
  const double scale = 3.81 / 254.0 / 3.0;  // T = 5: poses 0, 2, 4
  Batch b(5, 5);
  b.lane(0, 2.35f, 2.05f, 0.f);  // value v23 at every pose
  b.lane(1, 2.25f, 2.05f, 0.f);  // value v22 >= near_collision_cost: critical_cost
  b.lane(2, 2.35f, 2.05f, 0.f);
  b.pose(2, 2, 2.05f, 2.05f, 0.f);  // pose 2 on the lethal cell: a collision
  b.lane(3, 2.35f, 2.05f, 0.f);
  b.pose(1, 3, 2.05f, 2.05f, 0.f);  // pose 1 is not scored (step 2)
  b.lane(4, 0.5f, 0.5f, 0.f);
  const std::vector<double> sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 3 * v23 * scale, 1e-5);
  EXPECT_NEAR(sum[1], 3 * 300.0 * scale, 1e-4);
  EXPECT_NEAR(sum[2], 1000000.0 * scale, 1e-1);
  EXPECT_NEAR(sum[3], 3 * v23 * scale, 1e-5);
  EXPECT_EQ(sum[4], 0.0);
  // Near the goal the values are not scored, critical_cost still is.
  s.ref.goal = Pose::from_yaw({2.35, 2.25, 0.0}, 0.0);
  c->set_reference(s.ref);
  const std::vector<double> near = lane_sums(*c, b);
  EXPECT_EQ(near[0], 0.0);
  EXPECT_NEAR(near[1], 3 * 300.0 * scale, 1e-4);
}

TEST(ObstaclesCost, LethalThresholdMakesGradedCellsCollisions) {
  PlanarModel model;
  InitContext ctx;
  ctx.dynamics = &model;
  ctx.horizon = 4;
  ctx.config_dir = kSource + "/config";
  Reference ref;
  ref.goal = Pose::from_yaw({10.0, 10.0, 0.0}, 0.0);
  ctx.reference = &ref;
  Params p = {{"map_file", std::string("maps/comparison_costmap.yaml")},
              {"map_values", std::string("cost")},
              {"trajectory_weight", 20.0},
              {"inflation_radius", 0.1},
              {"cost_scaling_factor", 1.0},
              {"repulsion_weight", 0.0},
              {"collision_margin_distance", 0.0},
              {"inscribed_radius", 0.0}};
  std::string err;
  auto c = make_cost(p, ctx, &err);
  ASSERT_TRUE(c) << err;
  Batch b(4, 1);
  b.lane(0, 8.05f, 8.05f, 0.f);
  // 250: d = ln(253 / 250) m, trajectory_weight (0.1 - d) per step.
  EXPECT_NEAR(lane_sums(*c, b)[0], 4 * 20.0 * (0.1 - std::log(253.0 / 250.0)), 1e-4);
  p["lethal_threshold"] = std::int64_t{250};
  auto c2 = make_cost(p, ctx, &err);
  ASSERT_TRUE(c2) << err;
  EXPECT_EQ(lane_sums(*c2, b)[0], 20.0 * 100000.0);
}

TEST(ObstaclesCost, BadConfigurationsFailWithOneLineNamingTheParameter) {
  PointSetup s;
  std::string err;
  Params p = s.params;
  p["footprint"] = Matrix{{0.3, 0.1}, {-0.3, -0.1}, {0.3, -0.1}, {-0.3, 0.1}};  // edges cross
  EXPECT_FALSE(make_cost(p, s.ctx, &err));
  EXPECT_NE(err.find("footprint"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  p = s.params;
  p["consider_footprint"] = true;
  EXPECT_FALSE(make_cost(p, s.ctx, &err));
  EXPECT_NE(err.find("consider_footprint"), std::string::npos) << err;
  InitContext no_map = s.ctx;
  no_map.map = nullptr;
  EXPECT_FALSE(make_cost(s.params, no_map, &err));
  EXPECT_NE(err.find("map_file"), std::string::npos) << err;
  p = s.params;
  p["map_file"] = std::string("no_such_map.yaml");
  p["use_map"] = false;
  EXPECT_FALSE(make_cost(p, s.ctx, &err));
  EXPECT_NE(err.find("no_such_map.yaml"), std::string::npos) << err;
}

TEST(ObstaclesCost, IncrementalCostmapFollowsMapChangesAndEqualsARebuild) {
  PlanarModel model;
  VoxelGrid map = flat_map(60, 45, 0.1);
  InitContext ctx;
  ctx.dynamics = &model;
  ctx.map = &map;
  ctx.horizon = 10;
  const Params p = {{"inflation_radius", 0.45},
                    {"cost_scaling_factor", 3.0},
                    {"inscribed_radius", 0.12},
                    {"track_unknown_space", true}};
  std::string err;
  auto c = make_cost(p, ctx, &err);
  ASSERT_TRUE(c) << err;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ix(0, 59), iy(0, 44), kind(0, 9);
  for (int round = 0; round < 12; ++round) {
    const int n = 1 + round * 3;
    for (int i = 0; i < n; ++i) {
      const int k = kind(rng);
      map.set(ix(rng), iy(rng), 0, k < 6 ? Cell::kOccupied : k < 9 ? Cell::kFree : Cell::kUnknown);
    }
    if (round % 3 == 1) map.clear_changes();  // someone else (the core's device upload) cleared the list
    const std::uint64_t before = c->costmap().version();
    c->refresh_map();
    EXPECT_GE(c->costmap().version(), before);
    auto fresh = make_cost(p, ctx, &err);
    ASSERT_TRUE(fresh) << err;
    ASSERT_EQ(c->costmap().cell_count(), fresh->costmap().cell_count());
    int diff = 0;
    for (std::size_t i = 0; i < fresh->costmap().cell_count(); ++i)
      diff += c->costmap().data()[i] != fresh->costmap().data()[i];
    EXPECT_EQ(diff, 0) << "round " << round;
  }
  EXPECT_GT(c->costmap().count(costmap2d::LETHAL_OBSTACLE), 10u);
  EXPECT_GT(c->costmap().count(costmap2d::NO_INFORMATION), 0u);

  // A change in the cycle is seen by the next set_reference(), and only its neighbourhood is recomputed.
  c->mutable_costmap().clear_changes();
  map.set(30, 20, 0, Cell::kOccupied);
  map.set(31, 20, 0, Cell::kOccupied);
  c->set_reference(Reference{});
  EXPECT_EQ(c->costmap().at(30, 20), costmap2d::LETHAL_OBSTACLE);
  ASSERT_FALSE(c->costmap().all_dirty());
  const costmap2d::Window w = c->costmap().dirty_bounds();
  EXPECT_LE(w.x1 - w.x0, 2 + 2 * 5);
  EXPECT_LE(w.y1 - w.y0, 1 + 2 * 5);
}

TEST(ComparisonTask, CostmapCellsAreWhereTheTaskSays) {
  PlanarModel model;
  InitContext ctx;
  ctx.dynamics = &model;
  ctx.horizon = 100;
  ctx.config_dir = kSource + "/config";
  std::string err;
  auto c = make_cost({{"map_file", std::string("maps/comparison_costmap.yaml")},
                      {"map_values", std::string("cost")},
                      {"inflation_radius", 0.1},
                      {"cost_scaling_factor", 1.0}},
                     ctx, &err);
  ASSERT_TRUE(c) << err;
  const costmap2d::Costmap2D& m = c->base_costmap();
  EXPECT_EQ(m.nx(), 110);
  EXPECT_EQ(m.ny(), 110);
  EXPECT_DOUBLE_EQ(m.resolution(), 0.1);
  EXPECT_DOUBLE_EQ(m.origin_x(), 0.0);
  EXPECT_DOUBLE_EQ(m.origin_y(), 0.0);
  EXPECT_EQ(m.count(250), 16u + 25u + 9u);
  EXPECT_EQ(m.count(0), 110u * 110u - 50u);
  struct Square {
    int x0, y0, n;
  };
  for (const Square& q : {Square{80, 80, 4}, Square{40, 60, 5}, Square{60, 50, 3}}) {
    const int x1 = q.x0 + q.n - 1, y1 = q.y0 + q.n - 1;
    for (const auto& [x, y] : {std::pair{q.x0, q.y0}, {x1, q.y0}, {q.x0, y1}, {x1, y1}}) EXPECT_EQ(m.at(x, y), 250);
    EXPECT_EQ(m.at(q.x0 - 1, q.y0), 0);
    EXPECT_EQ(m.at(q.x0, q.y0 - 1), 0);
    EXPECT_EQ(m.at(x1 + 1, y1), 0);
    EXPECT_EQ(m.at(x1, y1 + 1), 0);
  }
  // World corners: the squares start at (8, 8), (4, 6), (6, 5) m.
  EXPECT_EQ(m.at_world(8.01, 8.01), 250);
  EXPECT_EQ(m.at_world(7.99, 8.01), 0);
  EXPECT_EQ(m.at_world(8.39, 8.39), 250);
  EXPECT_EQ(m.at_world(8.41, 8.39), 0);
  EXPECT_EQ(m.at_world(4.49, 6.49), 250);
  EXPECT_EQ(m.at_world(6.29, 5.29), 250);
  EXPECT_EQ(m.at_world(6.31, 5.29), 0);
  // No lethal cell: the inflation leaves the map as it is.
  for (std::size_t i = 0; i < m.cell_count(); ++i) ASSERT_EQ(c->costmap().data()[i], m.data()[i]);
}

TEST(ComparisonTask, BothConfigsLoadWithTheTasksSettings) {
  for (const char* name : {"bench_diff_drive_task.yaml", "ground_diff_drive_task.yaml"}) {
    SCOPED_TRACE(name);
    PipelineConfig cfg = load_pipeline(kSource + "/config/" + name, {"controller.rollouts=64"});
    EXPECT_EQ(cfg.controller.horizon, 100);
    EXPECT_DOUBLE_EQ(cfg.controller.dt, 0.02);
    EXPECT_DOUBLE_EQ(cfg.controller.lambda, 1.0);
    Registry registry(mppi_test::build_tree_only());
    BuildOptions bo;
    bo.with_transport = false;
    std::string err;
    auto p = build_pipeline(cfg, registry, bo, nullptr, &err);
    ASSERT_TRUE(p) << err;
    ASSERT_EQ(p->costs.size(), 3u);
    const Cost& obs = *p->costs[2].cost;
    EXPECT_EQ(obs.instance_name(), "costs.obstacles");
    // Through the base interface: a rollout on a cost-250 cell scores trajectory_weight (0.1 - d) per step,
    // one in free space nothing (state x, y, theta of diff_drive_wheels).
    ASSERT_EQ(p->dynamics->nx(), 3);
    Batch b(100, 2);
    b.lane(0, 8.05f, 8.05f, 0.f);
    b.lane(1, 2.0f, 2.0f, 0.f);
    const std::vector<double> sum = lane_sums(obs, b);
    EXPECT_NEAR(sum[0], 100 * 20.0 * (0.1 - std::log(253.0 / 250.0)), 1e-3);
    EXPECT_EQ(sum[1], 0.0);
    EXPECT_EQ(p->dynamics->nu(), 2);
    EXPECT_EQ(p->dynamics->control_spec().elements[0].name, "wl");
  }
}

// The task in closed loop (config/ground_diff_drive_task.yaml at K = 256): reaches the goal
// and no pose of the driven trajectory is on a cost-250 cell.
TEST(ComparisonTask, ClosedLoopReachesTheGoalWithoutTouchingAnObstacleCell) {
  PipelineConfig cfg = load_pipeline(kSource + "/config/ground_diff_drive_task.yaml",
                                     {"controller.rollouts=256", "controller.threads=2", "mission.timeout=80"});
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "ground_task";
  fs::remove_all(out);
  ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = 1;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string err;
  auto exec = Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  const RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "model_sim: last goal reached");

  PlanarModel model;
  InitContext ctx;
  ctx.dynamics = &model;
  ctx.horizon = 1;
  ctx.config_dir = kSource + "/config";
  auto c = make_cost({{"map_file", std::string("maps/comparison_costmap.yaml")}, {"map_values", std::string("cost")}},
                     ctx, &err);
  ASSERT_TRUE(c) << err;
  std::ifstream f(out / "trajectory.csv");
  ASSERT_TRUE(f) << "no trajectory.csv";
  std::string line;
  std::getline(f, line);
  int rows = 0;
  double lx = 0, ly = 0;
  while (std::getline(f, line)) {
    std::istringstream is(line);
    std::string a, b, cc;
    std::getline(is, a, ',');
    std::getline(is, b, ',');
    std::getline(is, cc, ',');
    lx = std::stod(b);
    ly = std::stod(cc);
    ASSERT_NE(c->base_costmap().at_world(lx, ly), 250) << "at t = " << a << " (" << lx << ", " << ly << ")";
    ++rows;
  }
  EXPECT_GT(rows, 100);
  EXPECT_LT(std::hypot(lx - 10.0, ly - 10.0), 0.4);
}

}  // namespace
