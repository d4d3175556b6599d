// CPU/GPU parity of the ground critics: every critic, with its activation
// decided on the host and per rollout, on random rollouts over an L-shaped
// path, K not a multiple of the block size; cost_power 1 and 2. Skips
// without a CUDA device.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/cuda_device.hpp"
#include "critic_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "mppi/cuda.hpp"
#include "mppi/cuda_refresh.hpp"
#include "mppi/optimizer.hpp"
#include "toy_dynamics.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using ground_test::Batch;
using ground_test::Params;
using ground_test::PlanarTestModel;
using ground_test::make_critic;

template <class T>
struct DeviceBuffer {
  T* p = nullptr;
  explicit DeviceBuffer(std::size_t n) { EXPECT_EQ(cudaMalloc(&p, std::max<std::size_t>(n, 1) * sizeof(T)), cudaSuccess); }
  ~DeviceBuffer() { cudaFree(p); }
};

// Runs critic c on the CPU (one block of all lanes) and on the device (the
// same states, x_0 row added) and compares the per-step costs times `weight`.
void expect_parity(Cost& c, const Batch& b, const Reference& ref, const std::string& what) {
  const int K = b.lanes, T = b.T, nx = b.nx, nu = b.nu, stride = K + 7;  // padded
  const double weight = 1.5;
  std::vector<float> cpu(static_cast<std::size_t>(T) * K);
  c.running_cost(b.xv(), b.uv(), cpu.data(), K);

  CostCuda* g = c.cuda();
  ASSERT_NE(g, nullptr);
  // Device layouts: x (T+1) x nx x stride, v T x nu x stride.
  std::vector<float> hx(static_cast<std::size_t>(T + 1) * nx * stride, 0.f), hv(static_cast<std::size_t>(T) * nu * stride, 0.f);
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < nx; ++i)
      for (int k = 0; k < K; ++k) hx[(static_cast<std::size_t>(t + 1) * nx + i) * stride + k] = b.x[(static_cast<std::size_t>(t) * nx + i) * K + k];
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      for (int k = 0; k < K; ++k) hv[(static_cast<std::size_t>(t) * nu + j) * stride + k] = b.u[(static_cast<std::size_t>(t) * nu + j) * K + k];
  DeviceBuffer<float> dx(hx.size()), dv(hv.size());
  DeviceBuffer<double> dout(static_cast<std::size_t>(T) * stride), dterm(stride);
  DeviceBuffer<IterationBlock> diter(1);
  const int path_n = ref.path ? ref.path_size : 0;
  DeviceBuffer<float> dpath(static_cast<std::size_t>(std::max(path_n, 1)) * 4);
  std::vector<float> hp(static_cast<std::size_t>(std::max(path_n, 1)) * 4, 0.f);
  for (int i = 0; i < path_n; ++i) {
    hp[4 * i] = static_cast<float>(ref.path[i].position[0]);
    hp[4 * i + 1] = static_cast<float>(ref.path[i].position[1]);
    hp[4 * i + 2] = static_cast<float>(ref.path[i].position[2]);
    hp[4 * i + 3] = static_cast<float>(ref.path[i].yaw());
  }
  IterationBlock it{};
  it.reference = make_device_reference(ref);
  it.reference.path_size = path_n;
  ASSERT_EQ(cudaMemcpy(dx.p, hx.data(), hx.size() * sizeof(float), cudaMemcpyHostToDevice), cudaSuccess);
  ASSERT_EQ(cudaMemcpy(dv.p, hv.data(), hv.size() * sizeof(float), cudaMemcpyHostToDevice), cudaSuccess);
  ASSERT_EQ(cudaMemcpy(dpath.p, hp.data(), hp.size() * sizeof(float), cudaMemcpyHostToDevice), cudaSuccess);
  ASSERT_EQ(cudaMemcpy(diter.p, &it, sizeof it, cudaMemcpyHostToDevice), cudaSuccess);
  ASSERT_EQ(cudaMemset(dout.p, 0, static_cast<std::size_t>(T) * stride * sizeof(double)), cudaSuccess);
  ASSERT_EQ(cudaMemset(dterm.p, 0, stride * sizeof(double)), cudaSuccess);

  DeviceBatch db;
  db.rollouts = K;
  db.stride = stride;
  db.horizon = T;
  db.dt = 0.1f;
  db.nx = nx;
  db.nu = nu;
  db.iter = diter.p;
  db.path = dpath.p;
  db.path_capacity = std::max(path_n, 1);
  CudaRefreshLayout layout(0, {g});
  void* host = nullptr;
  void* dev = nullptr;
  ASSERT_EQ(cudaMallocHost(&host, layout.bytes()), cudaSuccess);
  ASSERT_EQ(cudaMalloc(&dev, layout.bytes()), cudaSuccess);
  layout.bind(host, dev);
  std::string err;
  ASSERT_TRUE(g->prepare(db, &err)) << err;
  layout.bind(host, dev);
  g->before_replay(nullptr);
  ASSERT_EQ(cudaMemcpy(dev, host, layout.bytes(), cudaMemcpyHostToDevice), cudaSuccess);
  g->enqueue_cost(db, dx.p, dv.p, weight, dout.p, dterm.p, nullptr);
  ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess);
  std::vector<double> gpu(static_cast<std::size_t>(T) * stride), term(stride);
  ASSERT_EQ(cudaMemcpy(gpu.data(), dout.p, gpu.size() * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
  ASSERT_EQ(cudaMemcpy(term.data(), dterm.p, term.size() * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
  cudaFreeHost(host);
  cudaFree(dev);
  int nonzero = 0;
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < K; ++k) {
      const double want = weight * static_cast<double>(cpu[static_cast<std::size_t>(t) * K + k]);
      const double got = gpu[static_cast<std::size_t>(t) * stride + k];
      ASSERT_NEAR(got, want, 1e-5 * std::max(1.0, std::fabs(want))) << what << " t " << t << " k " << k;
      nonzero += want != 0.0;
    }
  for (int k = 0; k < K; ++k) EXPECT_EQ(term[k], 0.0) << what;
  EXPECT_GT(nonzero, 0) << what << ": the case scores nothing";
}

// Random rollouts around the first leg of an L-shaped path (omni controls).
Batch random_batch(int K, int T, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.f, 1.f);
  Batch b(T, 3, 3, K);
  for (int k = 0; k < K; ++k) {
    float x = 0.5f + 0.05f * n(rng), y = 0.05f * n(rng), h = 0.8f * n(rng);
    for (int t = 0; t < T; ++t) {
      const float vx = 0.3f + 0.4f * n(rng), vy = 0.3f * n(rng), wz = 1.2f * n(rng);
      b.U(t, 0, k) = vx;
      b.U(t, 1, k) = vy;
      b.U(t, 2, k) = wz;
      x += (vx * std::cos(h) - vy * std::sin(h)) * 0.1f;
      y += (vx * std::sin(h) + vy * std::cos(h)) * 0.1f;
      h += wz * 0.1f;
      b.pose(t, k, x, y, h);
    }
  }
  return b;
}

template <class C>
void check(const Params& p, bool vehicle_ext, const Batch& b, const Reference& ref, const std::string& what) {
  PlanarTestModel omni(true);
  InitContext ctx;
  ctx.dynamics = &omni;
  ctx.horizon = b.T;
  ctx.dt = 0.1;
  if (vehicle_ext) ctx.reference_extensions = {"vehicle_x", "vehicle_y", "vehicle_yaw"};
  std::string err;
  auto c = make_critic<C>(p, ctx, &err);
  ASSERT_NE(c, nullptr) << err;
  c->set_reference(ref);
  expect_parity(*c, b, ref, what);
}

TEST(GroundCriticsCuda, EveryCriticMatchesTheCpuPath) {
  REQUIRE_DEVICE();
  const int K = 301, T = 17;
  const Batch b = random_batch(K, T, 5);
  const auto path = ground_test::polyline({{0, 0}, {1.5, 0}, {1.5, 2}}, 0.1);
  Reference ref;
  ref.path = path.data();
  ref.path_size = static_cast<int>(path.size());
  ref.path_version = 1;
  ref.goal = path.back();
  ref.goal_orientation = true;
  ref.speed_limit = 0.8;
  ref.extension[0] = 0.5f;  // vehicle_x, vehicle_y, vehicle_yaw
  ref.extension[1] = 0.0f;
  ref.extension[2] = 1.2f;
  for (int power = 1; power <= 2; ++power) {
    for (bool host : {true, false}) {
      const std::string tag = std::string(host ? "host gate" : "lane gate") + ", power " + std::to_string(power);
      const Params pw{{"cost_power", std::int64_t(power)}};
      auto with = [&](Params p) {
        p.insert(pw.begin(), pw.end());
        return p;
      };
      check<ConstraintCritic>(with({{"vx_max", 0.4}, {"vy_max", 0.2}, {"wz_max", 1.0}}), host, b, ref, "constraint, " + tag);
      check<GoalCritic>(with({{"threshold_to_consider", 5.0}}), host, b, ref, "goal, " + tag);
      check<GoalAngleCritic>(with({{"threshold_to_consider", 5.0}, {"symmetric_yaw_tolerance", power == 2}}), host, b,
                             ref, "goal_angle, " + tag);
      check<PathFollowCritic>(with({}), host, b, ref, "path_follow, " + tag);
      check<PathAlignCritic>(with({{"offset_from_furthest", std::int64_t(2)}, {"trajectory_point_step", std::int64_t(3)},
                                   {"use_path_orientations", power == 2}}),
                             host, b, ref, "path_align, " + tag);
      for (std::int64_t mode = 0; mode <= 2; ++mode)
        check<PathAngleCritic>(with({{"mode", mode}, {"max_angle_to_furthest", 0.2}}), host, b, ref,
                               "path_angle mode " + std::to_string(mode) + ", " + tag);
      check<PreferForwardCritic>(with({}), host, b, ref, "prefer_forward, " + tag);
      check<TwirlingCritic>(with({}), host, b, ref, "twirling, " + tag);
      check<VelocityDeadbandCritic>(with({{"deadband_velocities", std::vector<double>{0.3, 0.2, 0.5}}}), host, b, ref,
                                    "velocity_deadband, " + tag);
    }
  }
}

TEST(GroundCriticsCuda, PathAlignWithoutADevicePathIsRefused) {
  REQUIRE_DEVICE();
  PlanarTestModel diff;
  InitContext ctx;
  ctx.dynamics = &diff;
  ctx.horizon = 4;
  ctx.dt = 0.1;
  std::string err;
  auto c = make_critic<PathAlignCritic>({}, ctx, &err);
  ASSERT_NE(c, nullptr) << err;
  CostCuda* g = c->cuda();
  CudaRefreshLayout layout(0, {g});
  std::vector<unsigned char> host(layout.bytes()), dev(layout.bytes());  // bound only, never read here
  layout.bind(host.data(), dev.data());
  DeviceBatch db;
  db.rollouts = 8;
  db.stride = 8;
  db.horizon = 4;
  db.nx = 3;
  db.nu = 2;
  EXPECT_FALSE(g->prepare(db, &err));
  EXPECT_NE(err.find("reference_path_capacity"), std::string::npos) << err;
}

// Through the core: the CPU and the CUDA optimizer, each with its own
// unicycle (the toy model, with a device half), Gaussian sampler and the
// pose-only critics (goal, goal_angle, path_follow, path_align, path_angle)
// over an L-shaped path, give the same rollout costs, weights and controls
// for five cycles (the path reaches the device through the core's upload,
// the critics' values through the refresh block of the captured graph).
TEST(GroundCriticsCuda, IterationParityThroughTheCore) {
  REQUIRE_DEVICE();
  const int K = 1000, T = 40;
  const double dt = 0.05;
  struct Set {
    PipelinePlugins p;
  };
  std::string err;
  auto make_set = [&](bool vehicle_ext) {
    Set s;
    auto dyn = std::make_shared<Unicycle>();
    dyn->configure(0.5, 1.9, -0.35);
    s.p.dynamics = dyn;
    auto sampler = std::make_shared<GaussianSampler>();
    sampler->configure_diagonal({0.2, 0.4});
    s.p.sampler = sampler;
    InitContext ctx;
    ctx.dynamics = dyn.get();
    ctx.horizon = T;
    ctx.dt = dt;
    ctx.rollouts = K;
    if (vehicle_ext) ctx.reference_extensions = {"vehicle_x", "vehicle_y", "vehicle_yaw"};
    auto add = [&](std::shared_ptr<Cost> c) {
      EXPECT_NE(c, nullptr) << err;
      if (c) s.p.costs.push_back({c, 1.0});
    };
    add(make_critic<GoalCritic>({{"threshold_to_consider", 3.0}}, ctx, &err));
    add(make_critic<GoalAngleCritic>({{"threshold_to_consider", 3.0}}, ctx, &err));
    add(make_critic<PathFollowCritic>({{"offset_from_furthest", std::int64_t(5)}}, ctx, &err));
    add(make_critic<PathAlignCritic>({{"offset_from_furthest", std::int64_t(4)}, {"cost_power", std::int64_t(2)}}, ctx,
                                     &err));
    add(make_critic<PathAngleCritic>({{"max_angle_to_furthest", 0.3}, {"mode", std::int64_t(1)}}, ctx, &err));
    return s;
  };
  const auto path = ground_test::polyline({{0, 0}, {1.5, 0}, {1.5, 2}}, 0.05);
  for (bool vehicle_ext : {true, false}) {
    Set a = make_set(vehicle_ext), b = make_set(vehicle_ext);
    ControllerSettings s;
    s.rollouts = K;
    s.horizon = T;
    s.dt = dt;
    s.rate = 20;
    s.lambda = 0.3;
    s.control_cost_scale = 0.0;
    s.threads = 2;
    s.seed = 7;
    s.backend = BackendChoice::kCpu;
    auto cpu = Optimizer::create(s, a.p, &err);
    ASSERT_NE(cpu, nullptr) << err;
    s.backend = BackendChoice::kCuda;
    auto gpu = Optimizer::create(s, b.p, &err);
    ASSERT_NE(gpu, nullptr) << err;
    ASSERT_EQ(gpu->backend(), Backend::kCuda);
    cpu->reset();
    gpu->reset();
    Reference ref;
    ref.path = path.data();
    ref.path_size = static_cast<int>(path.size());
    ref.path_version = 1;
    ref.goal = path.back();
    ref.goal_orientation = true;
    ref.speed_limit = 0.5;
    float x[3] = {0.2f, 0.1f, 0.6f};  // off the path, turned away: every critic has work
    for (int cycle = 0; cycle < 5; ++cycle) {
      ref.extension[0] = x[0];
      ref.extension[1] = x[1];
      ref.extension[2] = x[2];
      cpu->set_reference(ref);
      gpu->set_reference(ref);
      const float* uc = cpu->iterate(x);
      const float* ug = gpu->iterate(x);
      const std::string at = std::string(vehicle_ext ? "vehicle values" : "per-rollout gates") + ", cycle " +
                             std::to_string(cycle);
      EXPECT_NEAR(uc[0], ug[0], 1e-4) << at;
      EXPECT_NEAR(uc[1], ug[1], 1e-4) << at;
      const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
      double worst = 0, largest = 0;
      for (int k = 0; k < K; ++k) {
        worst = std::max(worst, std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k])));
        largest = std::max(largest, std::abs(sc[k]));
      }
      EXPECT_LT(worst, 1e-6) << at;
      EXPECT_GT(largest, 0.1) << at << ": the critics score nothing";
      const float v = uc[0], w = uc[1];
      cpu->shift();
      gpu->shift();
      x[0] += v * std::cos(x[2]) * static_cast<float>(dt);
      x[1] += v * std::sin(x[2]) * static_cast<float>(dt);
      x[2] += w * static_cast<float>(dt);
    }
  }
}

}  // namespace
