// CPU vs CUDA parity of the ground dynamics: the projection and the rollout
// of every model (plain, with acceleration limits and lag, with a command
// delay whose commands in flight reach the kernel through the refresh
// slice, and under a reference's speed limit that the clamp kernel reads from
// the iteration block) give bit-identical floats on both backends; the costs
// the fused rollout accepts. The tests that need a device skip with "no CUDA
// device: <reason>" where there is none.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/cuda_device.hpp"
#include "cuda/cuda_test_util.hpp"
#include "ground_dynamics.hpp"
#include "mppi/costmap2d/device_costmap.hpp"
#include "mppi/cuda.hpp"

using namespace mppi;
using mppi::plugins::AckermannDynamics;
using mppi::plugins::DiffDriveDynamics;
using mppi::plugins::DiffDriveWheelsDynamics;
using mppi::plugins::GroundDynamics;
using mppi::plugins::OmniDynamics;
using Params = std::map<std::string, ParamValue>;

namespace {

template <class D>
std::unique_ptr<GroundDynamics> make(const Params& params, double dt) {
  auto d = std::make_unique<D>();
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

struct Case {
  std::string name;
  std::function<std::unique_ptr<GroundDynamics>(double dt)> make;
};

std::vector<Case> cases() {
  const Params plain = {};
  const Params lag = {{"acceleration_limits", true}, {"actuator_time_constant", 0.15}, {"ax_max", 1.5},
                      {"az_max", 2.0}};
  Params delay = lag;
  delay["command_delay"] = 0.06;
  Params curvature = delay;
  curvature.erase("az_max");
  curvature["steering"] = std::string("curvature");
  Params wheels = {{"acceleration_limits", true}, {"actuator_time_constant", 0.1}, {"wheel_radius", 0.2},
                   {"track_width", 0.5}, {"command_delay", 0.04}};
  std::vector<Case> c;
  auto add = [&c](const std::string& n, auto factory) { c.push_back({n, factory}); };
  const std::vector<std::pair<std::string, Params>> variants = {{"", plain}, {"+lag", lag}, {"+delay", delay}};
  // Limits a model does not have: Ackermann has no yaw-acceleration limit, the wheel model
  // limits wheel accelerations instead of body ones.
  auto without = [](Params p, std::initializer_list<const char*> keys, const Params& own) {
    if (!p.count("acceleration_limits")) return p;
    for (const char* k : keys) p.erase(k);
    for (const auto& [k, v] : own) p[k] = v;
    return p;
  };
  for (const auto& [tag, p] : variants) {
    add("diff_drive" + tag, [p = p](double dt) { return make<DiffDriveDynamics>(p, dt); });
    add("omni" + tag, [p = p](double dt) { return make<OmniDynamics>(p, dt); });
    add("ackermann" + tag, [p = without(p, {"az_max"}, {{"steering_rate_max", 0.8}})](double dt) { return make<AckermannDynamics>(p, dt); });
    add("diff_drive_wheels" + tag,
        [p = without(p, {"ax_max", "az_max"}, {{"wheel_accel_max", 2.0}})](double dt) { return make<DiffDriveWheelsDynamics>(p, dt); });
  }
  add("ackermann+curvature", [curvature](double dt) { return make<AckermannDynamics>(curvature, dt); });
  add("diff_drive_wheels+task", [wheels](double dt) { return make<DiffDriveWheelsDynamics>(wheels, dt); });
  return c;
}

}  // namespace

TEST(GroundCuda, PrepareRefusesAWrongBatchOrAMissingRefreshSlice) {
  // Host-side checks: no device needed.
  auto d = make<DiffDriveDynamics>({{"command_delay", 0.06}}, 0.02);
  ASSERT_NE(d->cuda(), nullptr);
  EXPECT_EQ(d->cuda()->refresh_bytes(), 3 * 2 * sizeof(float));
  DeviceBatch b;
  b.nx = d->nx();
  b.nu = d->nu();
  std::string err;
  EXPECT_FALSE(d->cuda()->prepare(b, &err));
  EXPECT_NE(err.find("diff_drive: no refresh slice bound"), std::string::npos) << err;
  b.nx = 3;
  EXPECT_FALSE(d->cuda()->prepare(b, &err));
  EXPECT_NE(err.find("need nx = 4 and nu = 2"), std::string::npos) << err;
  auto plain = make<OmniDynamics>({}, 0.02);
  EXPECT_EQ(plain->cuda()->refresh_bytes(), 0u);
}

TEST(GroundCuda, ProjectionAndRolloutAreBitIdenticalToTheCpu) {
  REQUIRE_DEVICE();
  const int K = 300, S = 320, T = 60;
  const float dt = 0.02f;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    auto d = c.make(dt);
    ASSERT_TRUE(d && d->cuda());
    const int nx = d->nx(), nu = d->nu();
    std::mt19937 rng(11);
    std::normal_distribution<float> n01(0.f, 1.f);
    float lo[3], hi[3];
    d->control_bounds(lo, hi);
    // Commands sent in earlier cycles (the ones in flight with a delay).
    std::vector<float> prev(static_cast<size_t>(nu));
    auto observe_random = [&] {
      for (int j = 0; j < nu; ++j) prev[size_t(j)] = 0.5f * (lo[j] + hi[j]) + 0.6f * (hi[j] - lo[j]) * n01(rng);
      d->observe(nullptr, 0.0, prev.data());
    };
    for (int i = 0; i < 5; ++i) observe_random();
    IterationBlock it{};
    it.x0[0] = 1.25f;
    it.x0[1] = -0.5f;
    it.x0[2] = 2.9f;
    if (d->model_params().velocity_states)
      for (int j = 0; j < nu; ++j) it.x0[3 + j] = 0.5f * (hi[j] > 0.f ? hi[j] : 0.1f);
    if (d->model_params().delay_flag >= 0) it.x0[d->model_params().delay_flag] = 1.f;

    IterationBlock* d_it = nullptr;
    float *d_v = nullptr, *d_x = nullptr;
    const size_t nv = size_t(T) * nu * S, nxs = size_t(T + 1) * nx * S;
    ASSERT_EQ(cudaMalloc(&d_it, sizeof it), cudaSuccess);
    ASSERT_EQ(cudaMalloc(&d_v, sizeof(float) * nv), cudaSuccess);
    ASSERT_EQ(cudaMalloc(&d_x, sizeof(float) * nxs), cudaSuccess);
    DeviceBatch b;
    b.rollouts = K;
    b.stride = S;
    b.horizon = T;
    b.dt = dt;
    b.nx = nx;
    b.nu = nu;
    b.iter = d_it;
    mppi_cuda_test::RefreshDriver refresh({d->cuda()});
    ASSERT_TRUE(refresh.ok());
    std::string err;
    ASSERT_TRUE(d->cuda()->prepare(b, &err)) << err;

    // Two replays, a new command observed in between: the kernel must see
    // the commands in flight of each.
    for (int replay = 0; replay < 2; ++replay) {
      if (replay == 1) observe_random();
      // Replay 1 under a speed limit of 0.4 times the model's top speed (the reference the core
      // writes into the iteration block): the velocity bounds scaled alike on both backends.
      if (replay == 1) {
        const ground::ModelParams& P = d->model_params();
        const float top = P.model == ground::kWheels ? P.half_radius * (P.hi[0] + P.hi[1]) : P.hi[0];
        Reference ref;
        ref.speed_limit = 0.4 * top;
        d->set_reference(ref);
        it.reference = make_device_reference(ref);
        EXPECT_LT(d->speed_factor(), 1.f);
      }
      std::vector<float> v(nv);
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < nu; ++j)
          for (int k = 0; k < S; ++k)
            v[(size_t(t) * nu + j) * S + k] = 0.5f * (lo[j] + hi[j]) + 0.7f * (hi[j] - lo[j]) * n01(rng);
      // CPU
      std::vector<float> vc = v;
      d->project_controls(BatchView<float>{vc.data(), T, nu, K, S});
      if (replay == 1 && d->model_params().model != ground::kWheels) {
        for (int t = 0; t < T; ++t)
          for (int k = 0; k < K; ++k) {
            ASSERT_LE(vc[size_t(t) * nu * S + k], 0.2f + 1e-6f) << "vx under the limit";
          }
      }
      std::vector<float> xc(nxs, 0.f);
      for (int i = 0; i < nx; ++i)
        for (int k = 0; k < K; ++k) xc[size_t(i) * S + k] = it.x0[i];
      for (int t = 0; t < T; ++t)
        d->step(BatchView<const float>{xc.data() + size_t(t) * nx * S, 1, nx, K, S},
                BatchView<const float>{vc.data() + size_t(t) * nu * S, 1, nu, K, S}, dt,
                BatchView<float>{xc.data() + size_t(t + 1) * nx * S, 1, nx, K, S});
      // GPU: clamp, then rollout
      cudaMemcpy(d_it, &it, sizeof it, cudaMemcpyHostToDevice);
      cudaMemcpy(d_v, v.data(), sizeof(float) * nv, cudaMemcpyHostToDevice);
      cudaMemset(d_x, 0xff, sizeof(float) * nxs);  // poison: NaN everywhere
      refresh.refresh();
      d->cuda()->enqueue_clamp(b, d_v, nullptr);
      d->cuda()->enqueue_rollout(b, d_v, d_x, nullptr);
      ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess);
      std::vector<float> vg(nv), xg(nxs);
      cudaMemcpy(vg.data(), d_v, sizeof(float) * nv, cudaMemcpyDeviceToHost);
      cudaMemcpy(xg.data(), d_x, sizeof(float) * nxs, cudaMemcpyDeviceToHost);
      long long bad_v = 0, bad_x = 0;
      double worst = 0.0;
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < nu; ++j)
          for (int k = 0; k < K; ++k) {
            const size_t e = (size_t(t) * nu + j) * S + k;
            if (std::memcmp(&vg[e], &vc[e], sizeof(float)) != 0) ++bad_v;
          }
      for (int t = 0; t <= T; ++t)
        for (int i = 0; i < nx; ++i)
          for (int k = 0; k < K; ++k) {
            const size_t e = (size_t(t) * nx + i) * S + k;
            ASSERT_TRUE(std::isfinite(xc[e])) << "t=" << t << " i=" << i << " k=" << k;
            if (std::memcmp(&xg[e], &xc[e], sizeof(float)) != 0) {
              ++bad_x;
              worst = std::max(worst, double(std::abs(xg[e] - xc[e])));
            }
          }
      EXPECT_EQ(bad_v, 0) << "replay " << replay << ": projected controls that differ";
      EXPECT_EQ(bad_x, 0) << "replay " << replay << ": states that differ, worst by " << worst;
      // A predicted state is no longer a measured one.
      if (d->model_params().delay_flag >= 0) {
        EXPECT_EQ(xg[(size_t(nx) + size_t(d->model_params().delay_flag)) * S], 0.f);
      }
    }
    std::printf("[ ground ] %s: nx %d, nu %d, %d in flight: bit-identical over %d steps x %d rollouts\n",
                c.name.c_str(), nx, nu, d->delay_steps(), T, K);
    cudaFree(d_it);
    cudaFree(d_v);
    cudaFree(d_x);
  }
}

// The fused rollout with costs takes the ground critics and the obstacles
// cost (known by their keys, with their parameters, and for obstacles the
// costmap view), any mix of them up to kMaxFusedCosts, and nothing else. Host
// side only: runs without a device.
TEST(GroundCuda, FusedCostsAcceptOnlyTheCostsWhoseDeviceFunctionsItHas) {
  auto d = make<DiffDriveWheelsDynamics>({}, 0.02);
  DynamicsCuda* g = d->cuda();
  ASSERT_NE(g, nullptr);
  static const int params = 0;  // any non-null device pointer: only checked, never read here
  costmap2d::DeviceCostmapView view{};
  FusedCost critic;
  critic.key = "mppi.ground_critics/1";
  critic.params = &params;
  FusedCost obstacles;
  obstacles.key = "mppi.costmap_obstacles/1";
  obstacles.params = &params;
  obstacles.statics = &view;
  obstacles.statics_bytes = sizeof(view);
  auto list = [](std::vector<FusedCost> costs) {
    FusedCostList l;
    for (const FusedCost& c : costs) {
      l.cost[l.count] = c;
      l.weight[l.count] = 1.0;
      ++l.count;
    }
    return l;
  };
  EXPECT_TRUE(g->can_fuse_costs(list({critic, critic, obstacles})));
  EXPECT_TRUE(g->can_fuse_costs(list({obstacles})));
  EXPECT_FALSE(g->can_fuse_costs(FusedCostList{}));  // no cost
  FusedCost other = critic;
  other.key = "mppi.quadrotor_navigation/1";
  EXPECT_FALSE(g->can_fuse_costs(list({critic, other})));
  FusedCost unfusable;  // key null: the cost has no device function to offer
  EXPECT_FALSE(g->can_fuse_costs(list({critic, unfusable})));
  FusedCost no_params = critic;
  no_params.params = nullptr;
  EXPECT_FALSE(g->can_fuse_costs(list({no_params})));
  FusedCost no_map = obstacles;
  no_map.statics = nullptr;
  EXPECT_FALSE(g->can_fuse_costs(list({critic, no_map})));
  FusedCost wrong_map = obstacles;
  wrong_map.statics_bytes = sizeof(view) - 1;
  EXPECT_FALSE(g->can_fuse_costs(list({wrong_map})));
  FusedCostList full = list(std::vector<FusedCost>(kMaxFusedCosts, critic));
  EXPECT_TRUE(g->can_fuse_costs(full));
  full.count = kMaxFusedCosts + 1;
  EXPECT_FALSE(g->can_fuse_costs(full));
}
