// The reference's speed limit (Reference::speed_limit, which Nav2's
// speed_limit lowers through the transport) in the core's optimizer with the
// real diff_drive dynamics and the constraint critic: under 0.3 m/s the
// optimal sequence and the trajectory it gives stay within 0.3 m/s while the
// robot drives to a goal 20 m ahead; the limit lifted restores the full 0.5
// m/s. With CUDA the same pipeline on both backends gives the same command
// under the limit (skips without a device).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "critic_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "ground_dynamics.hpp"
#include "mppi/optimizer.hpp"
#ifdef MPPI_TEST_WITH_CUDA
#include "common/cuda_device.hpp"
#endif

namespace {

using namespace mppi;
using namespace mppi::plugins;
using ground_test::Params;
using ground_test::make_critic;

std::shared_ptr<DiffDriveDynamics> diff_drive(const Params& params, double dt) {
  auto d = std::make_shared<DiffDriveDynamics>();
  ParameterDeclarer decl;
  d->declare_parameters(decl);
  for (const auto& s : decl.specs()) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const ParamSpec* s = decl.find(k);
    EXPECT_NE(s, nullptr) << k;
    if (s) s->assign(v);
  }
  InitContext ctx;
  ctx.instance = "dynamics";
  ctx.dt = dt;
  std::string err;
  EXPECT_TRUE(d->init(ctx, &err)) << err;
  return d;
}

constexpr int kK = 256, kT = 30;
constexpr double kDt = 0.1;
constexpr int kCycles = 40;

PipelinePlugins pipeline(const Params& dyn_params) {
  PipelinePlugins p;
  auto dyn = diff_drive(dyn_params, kDt);
  p.dynamics = dyn;
  auto sampler = std::make_shared<GaussianSampler>();
  sampler->configure_diagonal({0.2, 0.4});  // Nav2's vx_std, wz_std
  p.sampler = sampler;
  InitContext ctx;
  ctx.dynamics = dyn.get();
  ctx.horizon = kT;
  ctx.dt = kDt;
  ctx.rollouts = kK;
  std::string err;
  auto add = [&](std::shared_ptr<Cost> c) {
    EXPECT_NE(c, nullptr) << err;
    if (c) p.costs.push_back({c, 1.0});
  };
  add(make_critic<ConstraintCritic>({}, ctx, &err));  // vx_max 0.5, like the dynamics
  add(make_critic<GoalCritic>({{"cost_weight", 20.0}, {"threshold_to_consider", 100.0}}, ctx, &err));
  return p;
}

ControllerSettings settings(BackendChoice backend) {
  ControllerSettings s;
  s.rollouts = kK;
  s.horizon = kT;
  s.dt = kDt;
  s.rate = 1.0 / kDt;
  s.lambda = 0.3;
  s.control_cost_scale = 0.0;
  s.threads = 1;
  s.seed = 5;
  s.backend = backend;
  return s;
}

struct Drive {
  double max_command = 0;     // |vx| of the commands sent
  double max_planned = 0;     // |vx| of every optimal sequence
  double max_trajectory = 0;  // speed along every optimal trajectory (its states)
  double travelled = 0;
};

// kCycles cycles toward a goal 20 m ahead under the reference's speed limit.
Drive drive(double speed_limit, const Params& dyn_params = {}) {
  Drive r;
  PipelinePlugins p = pipeline(dyn_params);
  std::string err;
  auto opt = Optimizer::create(settings(BackendChoice::kCpu), p, &err);
  EXPECT_NE(opt, nullptr) << err;
  if (!opt) return r;
  opt->reset();
  Reference ref;
  ref.goal.position = {20.0, 0.0, 0.0};
  ref.speed_limit = speed_limit;
  const int nx = opt->nx();
  std::vector<float> x(static_cast<std::size_t>(nx), 0.f);
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    opt->set_reference(ref);
    const float* u = opt->iterate(x.data());
    const float v = u[0], w = u[1];
    r.max_command = std::max(r.max_command, static_cast<double>(std::fabs(v)));
    const float* seq = opt->nominal_controls();
    for (int t = 0; t < kT; ++t) r.max_planned = std::max(r.max_planned, static_cast<double>(std::fabs(seq[t * 2])));
    const float* xs = opt->nominal_states();
    for (int t = 0; t < kT; ++t) {
      const double dx = xs[(t + 1) * nx] - xs[t * nx], dy = xs[(t + 1) * nx + 1] - xs[t * nx + 1];
      r.max_trajectory = std::max(r.max_trajectory, std::hypot(dx, dy) / kDt);
    }
    x[0] += v * std::cos(x[2]) * static_cast<float>(kDt);
    x[1] += v * std::sin(x[2]) * static_cast<float>(kDt);
    x[2] += w * static_cast<float>(kDt);
    opt->shift();
  }
  r.travelled = x[0];
  std::printf("[ speed limit %.2f ] command max %.4f, planned max %.4f, trajectory max %.4f, travelled %.3f m\n",
              speed_limit, r.max_command, r.max_planned, r.max_trajectory, r.travelled);
  return r;
}

}  // namespace

TEST(GroundSpeedLimit, OptimalTrajectoryStaysWithinTheReferenceSpeedLimit) {
  const Drive limited = drive(0.3);
  EXPECT_LE(limited.max_planned, 0.3 + 1e-6);
  EXPECT_LE(limited.max_trajectory, 0.3 + 1e-5);
  EXPECT_LE(limited.max_command, 0.3 + 1e-6);
  EXPECT_GT(limited.max_command, 0.27) << "it drives at the limit, not below it";
  EXPECT_LT(limited.travelled, 0.3 * kCycles * kDt + 1e-4);
  // Lifted (the reference's limit at or above vx_max): the full 0.5 m/s again.
  for (double lifted : {0.5, 1.5}) {
    const Drive full = drive(lifted);
    EXPECT_GT(full.max_command, 0.45) << lifted;
    EXPECT_GT(full.max_trajectory, 0.45) << lifted;
    EXPECT_LE(full.max_planned, 0.5 + 1e-6) << lifted;
    EXPECT_GT(full.travelled, limited.travelled + 0.5) << lifted;
  }
}

// With acceleration limits the reached velocities are states: those of the
// optimal trajectory stay within the limit too.
TEST(GroundSpeedLimit, ReachedVelocitiesStayWithinTheLimit) {
  const Drive limited = drive(0.3, {{"acceleration_limits", true}, {"ax_max", 3.0}, {"ax_min", -3.0}});
  EXPECT_LE(limited.max_planned, 0.3 + 1e-6);
  EXPECT_LE(limited.max_trajectory, 0.3 + 1e-5);
  EXPECT_GT(limited.max_command, 0.2);
}

// The constraint critic scores a rollout over the limit: the same controls
// cost more under 0.3 m/s than without a limit (its CriticParams are what the
// CUDA half reads, so both backends score alike).
TEST(GroundSpeedLimit, ConstraintCriticScoresUnderTheLimit) {
  auto dyn = diff_drive({}, kDt);
  InitContext ctx;
  ctx.dynamics = dyn.get();
  ctx.horizon = 1;
  ctx.dt = kDt;
  ctx.rollouts = 1;
  std::string err;
  auto c = make_critic<ConstraintCritic>({}, ctx, &err);
  ASSERT_NE(c, nullptr) << err;
  Reference ref;
  ref.speed_limit = 0.25;  // half of vx_max 0.5
  c->set_reference(ref);
  EXPECT_FLOAT_EQ(c->params().vx_max, 0.25f);
  EXPECT_FLOAT_EQ(c->params().vx_min, -0.175f);
  EXPECT_FLOAT_EQ(c->params().wz_max, 0.95f);
  ref.speed_limit = 1.5;
  c->set_reference(ref);
  EXPECT_FLOAT_EQ(c->params().vx_max, 0.5f);
  EXPECT_FLOAT_EQ(c->params().wz_max, 1.9f);
}

#ifdef MPPI_TEST_WITH_CUDA
// The CUDA backend honours the limit as the CPU one does: the ground clamp
// kernel reads it from the iteration block, the constraint critic from its
// refresh slice; the commands agree and stay within the limit. Both with
// the rollout and every cost in one kernel (its projection reads the limit
// too) and with the separate kernels.
class GroundSpeedLimitCuda : public ::testing::TestWithParam<bool> {};

TEST_P(GroundSpeedLimitCuda, CudaBackendMatchesTheCpuUnderTheLimit) {
  REQUIRE_DEVICE();
  PipelinePlugins a = pipeline({}), b = pipeline({});
  std::string err;
  auto cpu = Optimizer::create(settings(BackendChoice::kCpu), a, &err);
  ASSERT_NE(cpu, nullptr) << err;
  ControllerSettings gs = settings(BackendChoice::kCuda);
  gs.cuda_fuse_costs = GetParam();
  auto gpu = Optimizer::create(gs, b, &err);
  ASSERT_NE(gpu, nullptr) << err;
  ASSERT_EQ(gpu->backend(), Backend::kCuda);
  cpu->reset();
  gpu->reset();
  Reference ref;
  ref.goal.position = {20.0, 0.0, 0.0};
  float x[3] = {0.f, 0.f, 0.f};
  for (int cycle = 0; cycle < 10; ++cycle) {
    ref.speed_limit = cycle < 5 ? 0.3 : 1.5;  // limited, then lifted
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    const float* uc = cpu->iterate(x);
    const float* ug = gpu->iterate(x);
    EXPECT_NEAR(uc[0], ug[0], 1e-4) << "cycle " << cycle;
    EXPECT_NEAR(uc[1], ug[1], 1e-4) << "cycle " << cycle;
    const float* sg = gpu->nominal_controls();
    for (int t = 0; t < kT; ++t)
      EXPECT_LE(sg[t * 2], (cycle < 5 ? 0.3f : 0.5f) + 1e-6f) << "cycle " << cycle << ", step " << t;
    const float v = uc[0], w = uc[1];
    x[0] += v * std::cos(x[2]) * static_cast<float>(kDt);
    x[1] += v * std::sin(x[2]) * static_cast<float>(kDt);
    x[2] += w * static_cast<float>(kDt);
    cpu->shift();
    gpu->shift();
  }
}

INSTANTIATE_TEST_SUITE_P(FusedAndSeparate, GroundSpeedLimitCuda, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "fused" : "separate"; });
#endif
