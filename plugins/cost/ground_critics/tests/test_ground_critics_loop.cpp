// The ground critics in the core's CPU optimizer: a differential-drive test
// model follows an L-shaped path with Nav2's default critic set and weights
// (constraint, goal, goal_angle, path_align, path_follow, path_angle,
// prefer_forward) and ends at the path's end with its heading; the same
// pipeline with the path given by path_index only (no vehicle values) does too.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "critic_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "mppi/optimizer.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using ground_test::Params;
using ground_test::PlanarTestModel;
using ground_test::make_critic;

struct Outcome {
  double end_distance = 0, end_heading_error = 0, max_path_distance = 0, max_speed = 0;
};

double distance_to_path(const std::vector<Pose>& path, double x, double y) {
  double best = 1e9;
  for (const auto& p : path) best = std::min(best, std::hypot(p.position[0] - x, p.position[1] - y));
  return best;
}

Outcome fly(bool vehicle_values) {
  const int K = 256, T = 30;
  const double dt = 0.1;
  auto model = std::make_shared<PlanarTestModel>();
  model->set_bounds({-0.35f, -1.9f}, {0.5f, 1.9f});
  InitContext ctx;
  ctx.dynamics = model.get();
  ctx.horizon = T;
  ctx.dt = dt;
  ctx.rollouts = K;
  ctx.reference_extensions = vehicle_values ? std::vector<std::string>{"vehicle_x", "vehicle_y", "vehicle_yaw"}
                                            : std::vector<std::string>{"path_index"};
  std::string err;
  PipelinePlugins p;
  p.dynamics = model;
  auto sampler = std::make_shared<GaussianSampler>();
  sampler->configure_diagonal({0.2, 0.4});  // Nav2's vx_std, wz_std
  p.sampler = sampler;
  const auto add = [&](std::shared_ptr<Cost> c) {
    EXPECT_NE(c, nullptr) << err;
    if (c) p.costs.push_back({c, 1.0});
  };
  add(make_critic<ConstraintCritic>({}, ctx, &err));
  add(make_critic<GoalCritic>({}, ctx, &err));
  add(make_critic<GoalAngleCritic>({}, ctx, &err));
  add(make_critic<PathAlignCritic>({{"cost_weight", 14.0}}, ctx, &err));
  add(make_critic<PathFollowCritic>({{"offset_from_furthest", std::int64_t(5)}}, ctx, &err));
  add(make_critic<PathAngleCritic>({{"cost_weight", 2.0}, {"max_angle_to_furthest", 1.0}}, ctx, &err));
  add(make_critic<PreferForwardCritic>({}, ctx, &err));
  ControllerSettings s;
  s.rollouts = K;
  s.horizon = T;
  s.dt = dt;
  s.rate = 1.0 / dt;
  s.lambda = 0.3;  // Nav2's temperature
  s.control_cost_scale = 0.0;
  s.threads = 1;
  s.seed = 3;
  auto opt = Optimizer::create(s, p, &err);
  EXPECT_NE(opt, nullptr) << err;
  Outcome r;
  if (!opt) return r;
  opt->reset();

  const auto path = ground_test::polyline({{0, 0}, {2, 0}, {2, 2}}, 0.05);
  Reference ref;
  ref.path = path.data();
  ref.path_size = static_cast<int>(path.size());
  ref.path_version = 1;
  ref.goal = path.back();
  ref.goal_orientation = true;
  ref.speed_limit = 0.5;
  float x[3] = {0.f, 0.f, 0.f};
  int nearest = 0;
  for (int cycle = 0; cycle < 300; ++cycle) {
    // The test plays the reference provider: the vehicle's pose, or its progress along the path.
    for (int i = nearest; i < ref.path_size && i < nearest + 20; ++i)
      if (std::hypot(path[i].position[0] - x[0], path[i].position[1] - x[1]) <
          std::hypot(path[nearest].position[0] - x[0], path[nearest].position[1] - x[1]))
        nearest = i;
    if (vehicle_values) {
      ref.extension[0] = x[0];
      ref.extension[1] = x[1];
      ref.extension[2] = x[2];
    } else {
      ref.extension[0] = static_cast<float>(nearest);
    }
    opt->set_reference(ref);
    const float* u = opt->iterate(x);
    const float v = u[0], w = u[1];
    r.max_speed = std::max(r.max_speed, static_cast<double>(std::fabs(v)));
    x[0] += v * std::cos(x[2]) * static_cast<float>(dt);
    x[1] += v * std::sin(x[2]) * static_cast<float>(dt);
    x[2] += w * static_cast<float>(dt);
    opt->shift();
    r.max_path_distance = std::max(r.max_path_distance, distance_to_path(path, x[0], x[1]));
  }
  r.end_distance = std::hypot(x[0] - 2.0, x[1] - 2.0);
  r.end_heading_error = std::fabs(std::remainder(x[2] - M_PI / 2, 2 * M_PI));
  return r;
}

TEST(GroundCriticsLoop, Nav2DefaultCriticsFollowAnLShapedPathToItsEnd) {
  const Outcome r = fly(true);
  EXPECT_LT(r.end_distance, 0.05);
  EXPECT_LT(r.end_heading_error, 0.1);
  EXPECT_LT(r.max_path_distance, 0.25);  // the diagonal to the end would be 1.4 m off
  EXPECT_LE(r.max_speed, 0.5 + 1e-6);
}

TEST(GroundCriticsLoop, WithThePathIndexAloneTheRobotGetsThereToo) {
  const Outcome r = fly(false);
  EXPECT_LT(r.end_distance, 0.05);
  EXPECT_LT(r.end_heading_error, 0.1);
  EXPECT_LT(r.max_path_distance, 0.25);  // the diagonal to the end would be 1.4 m off
}

}  // namespace
