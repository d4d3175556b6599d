// Command-delay compensation in closed loop: a diff-drive robot follows a
// slalom path (the `path` reference, Nav2's path critics) in `ground_sim`,
// whose plant applies every command `kDelay` s after it is sent. With the
// matching model delay (the dynamics' command_delay) the robot tracks the path
// about as well as without any delay, and clearly better, with less yaw
// oscillation, than a controller whose model ignores the delay. Three short
// runs, lock-step and seeded (deterministic). The compensated case needs the
// path_align walk to start at the vehicle's path pose (its first predicted
// state lies the delay's travel ahead).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "common/maps_test_util.hpp"
#include "common/run_metrics.hpp"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"

namespace fs = std::filesystem;

namespace {

constexpr double kDelay = 0.8;   // s: 16 controller steps of 0.05 s
constexpr double kAmp = 1.2;     // m: the slalom's amplitude
constexpr double kWave = 1.4;    // m: its wavelength / (2 pi)
const std::string kVx = "1.0";   // m/s: vx_max and the mission's speed limit

// y = kAmp sin(x / kWave), x from 0 to 14 m, a pose every 0.1 m, each with the path's heading.
std::string slalom() {
  std::string s = "[";
  for (int i = 0; i <= 140; ++i) {
    const double x = 0.1 * i, y = kAmp * std::sin(x / kWave);
    const double yaw = std::atan2(kAmp / kWave * std::cos(x / kWave), 1.0);
    char b[96];
    std::snprintf(b, sizeof b, "%s[%.4f, %.4f, 0, %.4f]", i ? ", " : "", x, y, yaw);
    s += b;
  }
  return s + "]";
}

std::string pipeline_yaml(const std::string& world_file, double plant_delay, double model_delay) {
  return R"(
controller: {backend: cpu, rollouts: 384, horizon: 50, dt: 0.05, rate: 20, lambda: 1.0, noise_convention: paper,
             control_cost_scale: 0, tail_init: zero, threads: 1, seed: 3, reference_path_capacity: 512}
dynamics:
  plugin: diff_drive
  params: {vx_max: )" + kVx + R"(, vx_min: -0.3, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0, az_max: 3.5,
           command_delay: )" + std::to_string(model_delay) + R"(}
sampler: {plugin: gaussian, params: {sigma: [0.4, 0.9]}}
smoother: {plugin: savitzky_golay, params: {window: 9, order: 2, mode: history}}
costs:
  - {name: constraint, plugin: constraint, params: {cost_weight: 4.0, vx_max: )" + kVx + R"(, vx_min: -0.3, wz_max: 1.9}}
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1.4}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 20, threshold_to_consider: 0.5}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5}}
  - {name: prefer_forward, plugin: prefer_forward, params: {cost_weight: 5.0, threshold_to_consider: 0.5}}
world:
  plugin: ground_world
  params: {source: file, file: ")" + world_file + R"(", resolution: 0.1}
map: {plugin: ground_truth}
transport:
  plugin: ground_sim
  params: {vx_max: )" + kVx + R"(, vx_min: -0.3, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0, az_max: 3.5,
           estimator: truth, radius: 0.2, delay_mode: fixed, delay: )" + std::to_string(plant_delay) + R"(}
mission: {start: [0, 0, 0], start_yaw: )" + std::to_string(std::atan(kAmp / kWave)) + R"(, goals: [[14, )" +
         std::to_string(kAmp * std::sin(14.0 / kWave)) + R"(, 0]], goal_tolerance: 0.3, max_speed: )" + kVx + R"(, timeout: 40}
reference:
  plugin: path
  params: {poses: )" + slalom() + R"(, lookahead: 1.0}
run: {plots: false, save_maps: false}
)";
}

struct Loop {
  double path_error_rms = 0, path_error_max = 0, yaw_accel_rms = 0, time = 0, success = 0, collisions = 0;
};

Loop run_loop(const std::string& name, double plant_delay, double model_delay) {
  const std::string world_file = maps_test::temp_path("delay_loop_" + name + ".yaml");
  maps_test::write_file(world_file, "bounds: {min: [-3, -4], max: [17, 4], outside: wall}\n");
  Loop l;
  mppi::PipelineConfig cfg = mppi::parse_pipeline(pipeline_yaml(world_file, plant_delay, model_delay),
                                                  "delay_loop_" + name + ".yaml");
  const fs::path out = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / ("ground_delay_loop_" + name);
  fs::remove_all(out);
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.seed = 3;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  EXPECT_TRUE(exec) << error;
  if (exec) {
    const mppi::RunResult r = exec->run();
    EXPECT_TRUE(r.ok) << r.error;
    l.path_error_rms = mppi_test::metric(r, "path_error_rms_m");
    l.path_error_max = mppi_test::metric(r, "path_error_max_m");
    l.yaw_accel_rms = mppi_test::metric(r, "yaw_accel_rms_radps2");
    l.time = mppi_test::metric(r, "time_s");
    l.success = mppi_test::metric(r, "success");
    l.collisions = mppi_test::metric(r, "n_collisions");
  }
  std::remove(world_file.c_str());
  std::printf("%-12s path error rms %.3f max %.3f m, yaw accel rms %.2f rad/s^2, %.1f s, success %.0f\n", name.c_str(),
              l.path_error_rms, l.path_error_max, l.yaw_accel_rms, l.time, l.success);
  return l;
}

TEST(GroundSimDelayLoop, MatchingModelDelayTracksAsWithoutDelayAndBetterThanIgnoringIt) {
  const Loop none = run_loop("none", 0.0, 0.0);
  const Loop ignored = run_loop("ignored", kDelay, 0.0);
  const Loop compensated = run_loop("compensated", kDelay, kDelay);
  EXPECT_EQ(none.success, 1.0);
  EXPECT_EQ(compensated.success, 1.0);
  EXPECT_EQ(none.collisions + ignored.collisions + compensated.collisions, 0.0);
  // As good as without delay (within a quarter, or 3 cm).
  EXPECT_LT(compensated.path_error_rms, std::max(1.25 * none.path_error_rms, none.path_error_rms + 0.03));
  EXPECT_LT(compensated.yaw_accel_rms, 1.25 * none.yaw_accel_rms);
  // Clearly better than ignoring the delay: half the tracking error, calmer yaw, sooner at the end.
  EXPECT_LT(2.0 * compensated.path_error_rms, ignored.path_error_rms);
  EXPECT_LT(compensated.path_error_max, ignored.path_error_max);
  EXPECT_LT(1.3 * compensated.yaw_accel_rms, ignored.yaw_accel_rms);
  EXPECT_LT(compensated.time, ignored.time);
}

}  // namespace
