// The `guidance` reference in a full quadrotor pipeline built from YAML text
// (forest world, fov_observer map, simulator; a small K and T): it builds and
// flies towards the first goal without a collision, its figures reach the
// run's metrics; a stall it cannot recover from ends the run with status
// mission_failed and a one-line reason; a bad planner budget is a one-line
// error at its YAML position.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/run_metrics.hpp"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"

namespace fs = std::filesystem;

namespace {

std::string pipeline_yaml(const std::string& reference_params) {
  return R"(controller: {backend: cpu, rollouts: 192, horizon: 50, dt: 0.02, rate: 50, lambda: 300, nu: 1000,
             noise_convention: paper, weighting: total_cost, tail_init: nominal, threads: 1, control_cost_scale: 0,
             seed: 1}
dynamics:
  plugin: quadrotor
  params: {mass: 0.716, inertia: [0.007, 0.007, 0.012], arm_length: 0.17, kF: 8.54858e-6, kM: 0.016,
           max_rotor_speed: 838, disturbance_observer: true, disturbance_time_constant: 1.0}
sampler: {plugin: gaussian, params: {sigma: [0.5, 0.01, 0.01, 0.005]}}
costs:
  - name: navigation
    plugin: quadrotor_navigation
    params: {w_collision: 1.0e8, w_limits: 1.0e5, ceiling: 8.5, unknown_policy: free,
             q_slow: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0], q_fast: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0],
             goal_linear_beyond: 0.5, collision_radius: 0.15, ground_clearance: 0.4}
world:
  plugin: forest
  params: {mode: 3d, size: [20, 20, 8.5], spacing: 4, radius: 0.16, resolution: [1, 1, 0.2]}
map:
  plugin: fov_observer
  params: {fov: [5, 5, 3], units: m, anchor: forward, orientation: goal_angle}
transport:
  plugin: simulator
  params: {wind: false, noise: false, model_error: 0.0}
mission: {start: [0.0, 0.0, 1.0], start_yaw: 0.785, goals: [[16, 16, 1.5]], goal_tolerance: 1.0, max_speed: 1.5,
          timeout: 60}
reference:
  plugin: guidance
  params: )" + reference_params + R"(
run: {plots: false, save_maps: false}
)";
}

mppi::RunResult run(const std::string& name, const std::string& params, double duration) {
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(pipeline_yaml(params), name + ".yaml");
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / name;
  fs::remove_all(out);
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = 1;
  eo.quiet = true;
  eo.handle_signals = false;
  eo.duration = duration;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  if (!exec) {
    ADD_FAILURE() << error;
    return {};
  }
  return exec->run();
}

TEST(GuidancePipeline, FliesTowardsTheGoalWithoutACollision) {
  const mppi::RunResult r = run("guidance_pipeline_fly", "{lookahead: 3.0}", 10.0);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.status, mppi::RunStatus::kDuration) << r.stop_reason;
  EXPECT_EQ(mppi_test::metric(r, "n_collisions"), 0.0);
  EXPECT_GT(mppi_test::metric(r, "distance_m"), 4.0);
  EXPECT_GE(mppi_test::metric(r, "guidance_plans_found"), 1.0);
  EXPECT_EQ(mppi_test::metric(r, "guidance_failed"), 0.0);
  EXPECT_LT(mppi_test::metric(r, "guidance_longest_no_progress_s"), 4.0);
  EXPECT_GT(mppi_test::metric(r, "completion_percent"), 10.0);
}

TEST(GuidancePipeline, AnUnrecoverableStallEndsTheRunAsMissionFailed) {
  // Progress would need 100 m at once: every check is a stall.
  const mppi::RunResult r =
      run("guidance_pipeline_stall", "{progress_distance: 100, stuck_time: 0.3, recovery_time: 0.2}", 20.0);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.status, mppi::RunStatus::kMissionFailed) << r.stop_reason;
  EXPECT_EQ(r.stop_reason.rfind("mission failed: guidance: no progress towards goal 1 of 1", 0), 0u) << r.stop_reason;
  EXPECT_NE(r.stop_reason.find("every recovery failed"), std::string::npos);
  EXPECT_EQ(r.stop_reason.find('\n'), std::string::npos);
  EXPECT_EQ(mppi_test::metric(r, "guidance_recoveries"), 4.0);
  EXPECT_EQ(mppi_test::metric(r, "guidance_stuck_events"), 5.0);
  EXPECT_EQ(mppi_test::metric(r, "guidance_failed"), 1.0);
  EXPECT_LT(mppi_test::metric(r, "time_s"), 3.0);
  EXPECT_EQ(mppi::run_exit_code(r.status), 0);
}

TEST(GuidancePipeline, BadValuesAreOneLineErrorsAtTheirYamlPosition) {
  for (const char* params : {"{max_expansions: 0}", "{max_expansions: -3}", "{unknown_space: sometimes}"}) {
    std::string error;
    try {
      const mppi::PipelineConfig cfg = mppi::parse_pipeline(pipeline_yaml(params), "bad_guidance.yaml");
      mppi::ExecutiveOptions eo;
      eo.write_outputs = false;
      eo.quiet = true;
      eo.handle_signals = false;
      auto exec = mppi::Executive::create(cfg, eo, &error);
      EXPECT_FALSE(exec) << params;
    } catch (const std::exception& e) {
      error = e.what();
    }
    EXPECT_NE(error.find("bad_guidance.yaml:28:"), std::string::npos) << params << ": " << error;
    EXPECT_NE(error.find(std::string(params).find("unknown") != std::string::npos ? "unknown_space" : "max_expansions"),
              std::string::npos)
        << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
}

}  // namespace
