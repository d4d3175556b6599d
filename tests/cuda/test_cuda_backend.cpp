// CUDA backend: CPU/GPU parity of the sampler, the dynamics, the
// costs, a full iteration and a short closed loop; graph replay against the
// ungraphed path; sizes that are not multiples of the block size; a map
// update seen by the next iteration; clear errors (no device, out of memory)
// and the `auto` fallback. Plugins are the real ones, loaded by the registry
// from the build tree next to this executable.
#include <cuda_runtime.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/cuda_device.hpp"
#include "mppi/cost.hpp"
#include "mppi/cuda.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/registry.hpp"
#include "mppi/sampler.hpp"
#include "mppi/smoother.hpp"
#include "mppi/voxel_grid.hpp"
#include "common/registry_options.hpp"
#include "cuda_test_plugins.hpp"
#include "cuda_test_util.hpp"

namespace {

using namespace mppi;
using mppi_cuda_test::Params;
using mppi_cuda_test::Pipeline;

Registry& registry() { return mppi_cuda_test::build_registry(); }

template <class T>
std::shared_ptr<T> make(const std::string& name, PluginKind kind, const Params& params, InitContext ctx,
                        const std::string& instance) {
  return mppi_cuda_test::make_checked<T>(name, kind, params, ctx, instance);
}

struct CaptureLogger : Logger {
  std::vector<std::string> lines;
  void log(Level, const std::string& m) override { lines.push_back(m); }
};

ControllerSettings settings(BackendChoice backend, int K, int T, double lambda) {
  ControllerSettings s;
  s.backend = backend;
  s.rollouts = K;
  s.horizon = T;
  s.dt = 0.02;
  s.lambda = lambda;
  s.nu = 1000.0;
  s.seed = 11;
  s.threads = 2;
  return s;
}

// Planar double integrator, Gaussian noise, quadratic goal (reference-tracking), optional SG smoother.
Pipeline double_integrator(int K, int T, bool smooth) {
  Pipeline p;
  InitContext ctx;
  ctx.rollouts = K;
  ctx.horizon = T;
  ctx.dt = 0.02;
  p.dyn = make<Dynamics>("double_integrator", PluginKind::kDynamics, {{"max_accel", 3.0}}, ctx, "dynamics");
  ctx.dynamics = p.dyn.get();
  p.sampler = make<Sampler>("gaussian", PluginKind::kSampler, {{"sigma", std::vector<double>{1.0, 0.5}}}, ctx,
                            "sampler");
  if (smooth && T >= 5)
    p.smoother = make<Smoother>("savitzky_golay", PluginKind::kSmoother,
                                {{"window", std::int64_t(5)}, {"order", std::int64_t(2)}}, ctx, "smoother");
  auto c = make<Cost>("quadratic_goal", PluginKind::kCost,
                      {{"q", std::vector<double>{1, 1, 0.1, 0.1}}, {"terminal_weight", 5.0},
                       {"reference_dims", std::int64_t(2)}},
                      ctx, "costs.goal");
  p.costs.push_back({c, 2.0});
  return p;
}

// The paper's quadrotor with the navigation cost on a small forest-like map and SG smoothing.
Pipeline quadrotor(int K, int T, const std::string& sg_mode, const mppi_cuda_test::Params& cost_params = {}) {
  GridGeometry g;
  g.size = {20, 20, 20};
  g.resolution = {1.0, 1.0, 0.5};
  g.origin = {-10, -10, 0};
  auto map = std::make_unique<VoxelGrid>(g, Cell::kFree);
  for (int iz = 0; iz < 20; ++iz)  // a wall of pillars ahead of the start
    for (int iy = 0; iy < 20; iy += 3) map->set(13, iy, iz, Cell::kOccupied);
  std::string err;
  Pipeline p = mppi_cuda_test::quadrotor_pipeline(registry(), K, T, std::move(map), sg_mode, &err, cost_params);
  EXPECT_NE(p.dyn, nullptr) << err;
  return p;
}

Reference goal_ref(double x, double y, double z) {
  Reference r;
  r.goal.position = {x, y, z};
  r.goal.orientation = mppi::Pose::from_yaw({0, 0, 0}, 0.3).orientation;
  r.speed_limit = 1.5;
  return r;
}

std::unique_ptr<Optimizer> create(const ControllerSettings& s, const Pipeline& p, Logger* log = nullptr) {
  std::string err;
  auto o = Optimizer::create(s, p.plugins(), &err, log);
  EXPECT_NE(o, nullptr) << err;
  return o;
}

double max_scaled_diff(const float* a, const float* b, int T, int nu, const std::vector<double>& sigma) {
  double worst = 0;
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      worst = std::max(worst, std::abs(double(a[t * nu + j]) - double(b[t * nu + j])) / sigma[j]);
  return worst;
}

// ---------------------------------------------------------------------------

TEST(CudaBackend, WithoutDeviceCudaIsRefusedAndAutoFallsBack) {
  Pipeline p = double_integrator(64, 20, false);
  const bool have = mppi_test::device_problem().empty();
  std::string err;
  auto cuda = Optimizer::create(settings(BackendChoice::kCuda, 64, 20, 1.0), p.plugins(), &err);
  CaptureLogger log;
  auto aut = Optimizer::create(settings(BackendChoice::kAuto, 64, 20, 1.0), p.plugins(), &err, &log);
  ASSERT_NE(aut, nullptr) << err;
  if (have) {
    ASSERT_NE(cuda, nullptr) << err;
    EXPECT_EQ(cuda->backend(), Backend::kCuda);
    EXPECT_EQ(aut->backend(), Backend::kCuda);
  } else {
    EXPECT_EQ(cuda, nullptr);
    EXPECT_NE(err.find("no CUDA device"), std::string::npos) << err;
    EXPECT_EQ(aut->backend(), Backend::kCpu);
    bool logged = false;
    for (const auto& l : log.lines) logged |= l.find("backend auto") != std::string::npos;
    EXPECT_TRUE(logged) << "auto fell back without a log line";
  }
}

TEST(CudaBackend, OutOfDeviceMemoryNamesTheStageAndSizes) {
  REQUIRE_DEVICE();
  const int K = 300000000, T = 100;  // ~240 GB of controls alone
  InitContext ctx;
  ctx.rollouts = K;
  ctx.horizon = T;
  ctx.dt = 0.02;
  Pipeline p;
  p.dyn = make<Dynamics>("double_integrator", PluginKind::kDynamics, {}, ctx, "dynamics");
  ctx.dynamics = p.dyn.get();
  p.sampler = make<Sampler>("gaussian", PluginKind::kSampler, {{"sigma", std::vector<double>{1.0, 1.0}}}, ctx,
                            "sampler");
  p.costs.push_back({make<Cost>("quadratic_goal", PluginKind::kCost, {{"q", std::vector<double>{1, 1, 1, 1}}},
                                ctx, "costs.goal"),
                     1.0});
  std::string err;
  auto o = Optimizer::create(settings(BackendChoice::kCuda, K, T, 1.0), p.plugins(), &err);
  EXPECT_EQ(o, nullptr);
  EXPECT_NE(err.find("cannot allocate"), std::string::npos) << err;
  EXPECT_NE(err.find("K=300000000"), std::string::npos) << err;
  EXPECT_NE(err.find("T=100"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << "one line: " << err;
}

// Sampler: the GPU half draws the same numbers as the CPU half.
TEST(CudaBackend, SamplerParityDiagonalAndFullCovariance) {
  REQUIRE_DEVICE();
  const int K = 1000, S = 1024, T = 17, nu = 4;
  for (int full = 0; full < 2; ++full) {
    InitContext ctx;
    ctx.rollouts = K;
    ctx.horizon = T;
    Params prm;
    if (full)
      prm["covariance"] = Matrix{{1.0, 0.3, 0, 0}, {0.3, 2.0, 0.1, 0}, {0, 0.1, 0.5, 0}, {0, 0, 0, 0.01}};
    else
      prm["sigma"] = std::vector<double>{1.0, 2.0, 0.1, 0.05};
    prm["mean"] = std::vector<double>{0.1, 0, -0.2, 0};
    auto s = make<Sampler>("gaussian", PluginKind::kSampler, prm, ctx, "sampler");
    ASSERT_TRUE(s && s->cuda());
    s->set_scale(3.0);
    std::vector<float> cpu(size_t(T) * nu * S, 0.f), gpu(cpu.size(), -7.f);
    s->sample(NoiseKey{99, 5, 0}, BatchView<float>{cpu.data(), T, nu, K, S});
    IterationBlock it{};
    it.seed = 99;
    it.iteration = 5;
    IterationBlock* d_it = nullptr;
    float* d_eps = nullptr;
    ASSERT_EQ(cudaMalloc(&d_it, sizeof it), cudaSuccess);
    ASSERT_EQ(cudaMalloc(&d_eps, sizeof(float) * gpu.size()), cudaSuccess);
    cudaMemcpy(d_it, &it, sizeof it, cudaMemcpyHostToDevice);
    cudaMemcpy(d_eps, gpu.data(), sizeof(float) * gpu.size(), cudaMemcpyHostToDevice);
    DeviceBatch b;
    b.rollouts = K;
    b.stride = S;
    b.horizon = T;
    b.nu = nu;
    b.iter = d_it;
    mppi_cuda_test::RefreshDriver refresh({s->cuda()});
    ASSERT_TRUE(refresh.ok());
    std::string err;
    ASSERT_TRUE(s->cuda()->prepare(b, &err)) << err;
    refresh.refresh();
    s->cuda()->enqueue_sample(b, d_eps, nullptr);
    ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess);
    cudaMemcpy(gpu.data(), d_eps, sizeof(float) * gpu.size(), cudaMemcpyDeviceToHost);
    cudaFree(d_it);
    cudaFree(d_eps);
    double worst = 0;
    long exact = 0, n = 0;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int k = 0; k < K; ++k) {
          const float a = cpu[(size_t(t) * nu + j) * S + k], g = gpu[(size_t(t) * nu + j) * S + k];
          worst = std::max(worst, double(std::abs(a - g)) / (1.0 + std::abs(a)));
          exact += a == g;
          ++n;
        }
    EXPECT_LT(worst, 1e-6) << (full ? "full" : "diagonal");
    std::printf("[ sampler  ] %s covariance: %ld of %ld normals bit-identical, worst rel diff %.3g\n",
                full ? "full" : "diagonal", exact, n, worst);
  }
}

// Dynamics: the GPU rollout of the same controls matches the CPU step.
TEST(CudaBackend, DynamicsParityQuadrotorAndDoubleIntegrator) {
  REQUIRE_DEVICE();
  for (const std::string name : {"quadrotor", "double_integrator"}) {
    const int K = 777, S = 800, T = 150;
    InitContext ctx;
    ctx.rollouts = K;
    ctx.horizon = T;
    ctx.dt = 0.02;
    auto d = make<Dynamics>(name, PluginKind::kDynamics, {}, ctx, "dynamics");
    ASSERT_TRUE(d && d->cuda());
    const int nx = d->nx(), nu = d->nu();
    std::mt19937 rng(3);
    std::normal_distribution<float> n01(0.f, 1.f);
    std::vector<float> u0(nu);
    d->nominal_control(u0.data());
    std::vector<float> v(size_t(T) * nu * S);
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int k = 0; k < S; ++k)
          v[(size_t(t) * nu + j) * S + k] = u0[j] + (j == 0 ? 0.5f : 2e-4f) * n01(rng);
    std::vector<float> vc = v;
    d->project_controls(BatchView<float>{vc.data(), T, nu, K, S});
    IterationBlock it{};
    for (int i = 0; i < nx; ++i) it.x0[i] = 0.1f * (i + 1);
    // CPU rollout
    std::vector<float> xc(size_t(T + 1) * nx * S, 0.f);
    for (int i = 0; i < nx; ++i)
      for (int k = 0; k < K; ++k) xc[size_t(i) * S + k] = it.x0[i];
    for (int t = 0; t < T; ++t)
      d->step(BatchView<const float>{xc.data() + size_t(t) * nx * S, 1, nx, K, S},
              BatchView<const float>{vc.data() + size_t(t) * nu * S, 1, nu, K, S}, 0.02f,
              BatchView<float>{xc.data() + size_t(t + 1) * nx * S, 1, nx, K, S});
    // GPU: clamp then rollout
    IterationBlock* d_it;
    float *d_v, *d_x;
    ASSERT_EQ(cudaMalloc(&d_it, sizeof it), cudaSuccess);
    ASSERT_EQ(cudaMalloc(&d_v, sizeof(float) * v.size()), cudaSuccess);
    ASSERT_EQ(cudaMalloc(&d_x, sizeof(float) * xc.size()), cudaSuccess);
    cudaMemcpy(d_it, &it, sizeof it, cudaMemcpyHostToDevice);
    cudaMemcpy(d_v, v.data(), sizeof(float) * v.size(), cudaMemcpyHostToDevice);
    cudaMemset(d_x, 0xff, sizeof(float) * xc.size());  // poison: NaN everywhere
    DeviceBatch b;
    b.rollouts = K;
    b.stride = S;
    b.horizon = T;
    b.dt = 0.02f;
    b.nx = nx;
    b.nu = nu;
    b.iter = d_it;
    // The part's per-replay values (the quadrotor's observer estimate) through
    // a refresh block of its own: the core is not driving it here.
    mppi_cuda_test::RefreshDriver refresh({d->cuda()});
    ASSERT_TRUE(refresh.ok());
    std::string err;
    ASSERT_TRUE(d->cuda()->prepare(b, &err)) << err;
    refresh.refresh();
    d->cuda()->enqueue_clamp(b, d_v, nullptr);
    d->cuda()->enqueue_rollout(b, d_v, d_x, nullptr);
    ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess);
    std::vector<float> vg(v.size()), xg(xc.size());
    cudaMemcpy(vg.data(), d_v, sizeof(float) * v.size(), cudaMemcpyDeviceToHost);
    cudaMemcpy(xg.data(), d_x, sizeof(float) * xc.size(), cudaMemcpyDeviceToHost);
    cudaFree(d_it);
    cudaFree(d_v);
    cudaFree(d_x);
    double wv = 0, wx = 0;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int k = 0; k < K; ++k) {
          const size_t i = (size_t(t) * nu + j) * S + k;
          wv = std::max(wv, double(std::abs(vg[i] - vc[i])) / (1e-3 + std::abs(vc[i])));
        }
    for (int t = 0; t <= T; ++t)
      for (int i = 0; i < nx; ++i)
        for (int k = 0; k < K; ++k) {
          const size_t e = (size_t(t) * nx + i) * S + k;
          ASSERT_TRUE(std::isfinite(xg[e])) << name << " t=" << t << " i=" << i << " k=" << k;
          wx = std::max(wx, double(std::abs(xg[e] - xc[e])) / (1.0 + std::abs(xc[e])));
        }
    EXPECT_LT(wv, 1e-6) << name << ": projection";
    // Near hover the flight is not chaotic; the device's fast sin/cos
    // (~1e-6) and Eigen's differ, and the difference grows along 150 steps.
    EXPECT_LT(wx, name == "quadrotor" ? 2e-3 : 1e-6) << name << ": states after " << T << " steps";
    std::printf("[ dynamics ] %s: projection worst rel %.3g, states worst rel %.3g over %d steps\n", name.c_str(),
                wv, wx, T);
  }
}

// Full iteration, double integrator (no transcendental functions: the two
// backends compute the same floats up to reduction order), several sizes
// that are not multiples of the block sizes (32 lanes, 128/256 threads).
TEST(CudaBackend, IterationParityDoubleIntegratorAtOddSizes) {
  REQUIRE_DEVICE();
  const std::vector<std::pair<int, int>> sizes = {{1, 1}, {31, 5}, {33, 60}, {257, 7}, {1000, 50}, {2700, 150}};
  for (auto [K, T] : sizes) {
    Pipeline pc = double_integrator(K, T, true), pg = double_integrator(K, T, true);
    auto cpu = create(settings(BackendChoice::kCpu, K, T, 1.0), pc);
    auto gpu = create(settings(BackendChoice::kCuda, K, T, 1.0), pg);
    ASSERT_TRUE(cpu && gpu);
    ASSERT_EQ(gpu->backend(), Backend::kCuda);
    const Reference ref = goal_ref(2.0, -1.0, 0.0);
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    const float x0[4] = {0.f, 0.f, 0.3f, -0.2f};
    const float* uc = cpu->iterate(x0);
    const float* ug = gpu->iterate(x0);
    EXPECT_NEAR(uc[0], ug[0], 1e-3 * 1.0) << "K=" << K << " T=" << T;
    const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
    double worst_s = 0;
    for (int k = 0; k < K; ++k) worst_s = std::max(worst_s, std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k])));
    EXPECT_LT(worst_s, 1e-6) << "K=" << K << " T=" << T;
    const std::vector<double> wc = cpu->weights(), wg = gpu->weights();
    double worst_w = 0;
    for (int k = 0; k < K; ++k) worst_w = std::max(worst_w, std::abs(wc[k] - wg[k]));
    EXPECT_LT(worst_w, 1e-6) << "K=" << K << " T=" << T;
    const double du = max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 2, {1.0, 0.5});
    EXPECT_LT(du, 1e-3) << "K=" << K << " T=" << T;
    EXPECT_NEAR(cpu->diagnostics().effective_sample_size, gpu->diagnostics().effective_sample_size,
                1e-6 * cpu->diagnostics().effective_sample_size);
    std::printf("[ parity   ] double integrator K=%d T=%d: |dS|/S %.3g, |dw| %.3g, |du|/sigma %.3g\n", K, T,
                worst_s, worst_w, du);
  }
}

// Full iteration, the paper's quadrotor problem with the voxel map and SG
// smoothing (both edge modes). lambda is raised so that the ulp-level
// differences of sin/cos between Eigen (CPU) and the device (~1e-6 of S)
// stay far below lambda; with the paper's lambda = 0.02 the weights
// collapse onto one rollout and parity is then about picking the same one.
TEST(CudaBackend, IterationParityQuadrotorNavigation) {
  REQUIRE_DEVICE();
  for (const std::string mode : {"mirror", "history"}) {
    const int K = 2700, T = 150;
    Pipeline pc = quadrotor(K, T, mode), pg = quadrotor(K, T, mode);
    auto cpu = create(settings(BackendChoice::kCpu, K, T, 1000.0), pc);
    auto gpu = create(settings(BackendChoice::kCuda, K, T, 1000.0), pg);
    ASSERT_TRUE(cpu && gpu);
    const Reference ref = goal_ref(8.0, 2.0, 3.0);
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    float x0[12] = {0, 0, 2.0f, 0, 0, 0.1f, 0.5f, 0, 0, 0, 0, 0};
    const std::vector<double> sigma = mppi_cuda_test::paper_sigma();
    for (int step = 0; step < 3; ++step) {  // three cycles, so the history mode sees a history
      cpu->iterate(x0);
      gpu->iterate(x0);
      const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
      // Rollouts that tumble (attitude or speed limits hit, S >= 1e5) are
      // chaotic: ulp-level differences of sin/cos grow without bound there.
      // The others must agree closely; all of them in the median.
      double worst_s = 0;
      std::vector<double> rel(K);
      int collide_c = 0, collide_g = 0;
      for (int k = 0; k < K; ++k) {
        rel[k] = std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k]));
        if (sc[k] < 1e5) worst_s = std::max(worst_s, rel[k]);
        collide_c += sc[k] >= 1e8;
        collide_g += sg[k] >= 1e8;
      }
      std::nth_element(rel.begin(), rel.begin() + K / 2, rel.end());
      EXPECT_LT(rel[K / 2], 1e-4) << mode << " step " << step << ": median";
      const double du = max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 4, sigma);
      std::printf("[ parity   ] quadrotor %s step %d: |dS|/S %.3g, |du|/sigma %.3g, colliding %d/%d\n",
                  mode.c_str(), step, worst_s, du, collide_c, collide_g);
      EXPECT_LT(worst_s, 1e-3) << mode << " step " << step;
      EXPECT_LE(std::abs(collide_c - collide_g), K / 100) << mode << " step " << step;
      EXPECT_LT(du, 1e-3) << mode << " step " << step;
      cpu->shift();
      gpu->shift();
      x0[0] += 0.01f;
    }
  }
}

// The clearance ring and the speed-weighted C1 of quadrotor_navigation
// (clearance_radius, w_clearance, collision_speed): the same costs on both
// backends, rollouts passing the wall of pillars.
TEST(CudaBackend, IterationParityQuadrotorNavigationClearanceTerms) {
  REQUIRE_DEVICE();
  const int K = 2700, T = 150;
  const mppi_cuda_test::Params cp = {
      {"clearance_radius", 0.6}, {"w_clearance", 300.0}, {"collision_speed", 0.5}, {"collision_radius", 0.15}};
  Pipeline pc = quadrotor(K, T, "mirror", cp), pg = quadrotor(K, T, "mirror", cp);
  auto cpu = create(settings(BackendChoice::kCpu, K, T, 1000.0), pc);
  auto gpu = create(settings(BackendChoice::kCuda, K, T, 1000.0), pg);
  ASSERT_TRUE(cpu && gpu);
  const Reference ref = goal_ref(8.0, 2.0, 3.0);
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  float x0[12] = {1.5f, 0, 2.0f, 0, 0, 0.1f, 1.0f, 0, 0, 0, 0, 0};
  {
    // The terms are active here: the same rollouts cost more than without them.
    Pipeline p0 = quadrotor(K, T, "mirror", {{"collision_radius", 0.15}});
    auto cpu0 = create(settings(BackendChoice::kCpu, K, T, 1000.0), p0);
    ASSERT_TRUE(cpu0);
    cpu0->set_reference(ref);
    cpu0->iterate(x0);
    float x1[12];
    std::copy(x0, x0 + 12, x1);
    Pipeline p1 = quadrotor(K, T, "mirror", cp);
    auto cpu1 = create(settings(BackendChoice::kCpu, K, T, 1000.0), p1);
    ASSERT_TRUE(cpu1);
    cpu1->set_reference(ref);
    cpu1->iterate(x1);
    const std::vector<double> s0 = cpu0->costs(), s1 = cpu1->costs();
    int raised = 0;
    for (int k = 0; k < K; ++k) raised += s1[k] > s0[k] + 1.0;
    EXPECT_GT(raised, K / 10);
  }
  for (int step = 0; step < 3; ++step) {
    cpu->iterate(x0);
    gpu->iterate(x0);
    const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
    double worst_s = 0;
    std::vector<double> rel(K);
    for (int k = 0; k < K; ++k) {
      rel[k] = std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k]));
      if (sc[k] < 1e5) worst_s = std::max(worst_s, rel[k]);
    }
    std::nth_element(rel.begin(), rel.begin() + K / 2, rel.end());
    std::printf("[ parity   ] quadrotor clearance terms step %d: |dS|/S %.3g, median %.3g\n", step, worst_s,
                rel[K / 2]);
    EXPECT_LT(rel[K / 2], 1e-4) << "step " << step << ": median";
    EXPECT_LT(worst_s, 1e-3) << "step " << step;
    cpu->shift();
    gpu->shift();
    x0[0] += 0.01f;
  }
}

// controller.cuda_fusion: the gaussian sampler writing the perturbed controls
// and the quadrotor rolling out with quadrotor_navigation in one kernel (no
// stored states) must give what the separate kernels give, at a K that is not
// a multiple of the block sizes, with recorded rollouts on (states stored
// for them) and off.

// a and b track `ref` for `steps` cycles from x0 (x0[0] += dx after each,
// shift() in between): every cost, the command, the whole nominal sequence
// and the minimum cost must be the same floats.
void expect_identical_cycles(Optimizer& a, Optimizer& b, const Reference& ref, int K, int T, float* x0, int steps,
                             float dx, const char* tag) {
  a.set_reference(ref);
  b.set_reference(ref);
  for (int step = 0; step < steps; ++step) {
    const float* ca = a.iterate(x0);
    const float* cb = b.iterate(x0);
    for (int j = 0; j < 4; ++j) ASSERT_EQ(ca[j], cb[j]) << tag << " step " << step;
    const std::vector<double> sa = a.costs(), sb = b.costs();
    int identical = 0;
    for (int k = 0; k < K; ++k) identical += sa[k] == sb[k];
    std::printf("[ %-8s ] K=%d step %d: %d/%d costs bit-identical\n", tag, K, step, identical, K);
    EXPECT_EQ(identical, K) << tag << " step " << step;
    const float* ua = a.nominal_controls();
    const float* ub = b.nominal_controls();
    for (int i = 0; i < T * 4; ++i) ASSERT_EQ(ua[i], ub[i]) << tag << " step " << step << " element " << i;
    EXPECT_EQ(a.diagnostics().min_cost, b.diagnostics().min_cost) << tag << " step " << step;
    a.shift();
    b.shift();
    x0[0] += dx;
  }
}

TEST(CudaBackend, FusedKernelsGiveTheSeparateKernelsResults) {
  REQUIRE_DEVICE();
  for (int vis : {0, 5}) {
    const int K = 3001, T = 150;
    Pipeline pa = quadrotor(K, T, "history"), pb = quadrotor(K, T, "history");
    ControllerSettings sa = settings(BackendChoice::kCuda, K, T, 1000.0), sb = sa;
    sa.cuda_fusion = CudaFusion::kOff;
    sb.cuda_fusion = CudaFusion::kOn;
    sa.visualize_rollouts = sb.visualize_rollouts = vis;
    CaptureLogger log;
    auto plain = create(sa, pa);
    auto fused = create(sb, pb, &log);
    ASSERT_TRUE(plain && fused);
    bool engaged = false;
    for (const auto& l : log.lines)
      engaged |= l.find("perturbed sampling on") != std::string::npos &&
                 l.find("rollout with cost on") != std::string::npos;
    EXPECT_TRUE(engaged) << "the fused kernels were not used";
    const Reference ref = goal_ref(8.0, 2.0, 3.0);
    plain->set_reference(ref);
    fused->set_reference(ref);
    float x0[12] = {0, 0, 2.0f, 0, 0, 0.1f, 0.5f, 0, 0, 0, 0, 0};
    const std::vector<double> sigma = mppi_cuda_test::paper_sigma();
    for (int step = 0; step < 3; ++step) {
      plain->iterate(x0);
      fused->iterate(x0);
      const std::vector<double> sa_ = plain->costs(), sb_ = fused->costs();
      int identical = 0;
      double worst = 0;
      for (int k = 0; k < K; ++k) {
        identical += sa_[k] == sb_[k];
        if (sa_[k] < 1e5) worst = std::max(worst, std::abs(sa_[k] - sb_[k]) / (1.0 + std::abs(sa_[k])));
      }
      const double du = max_scaled_diff(plain->nominal_controls(), fused->nominal_controls(), T, 4, sigma);
      std::printf("[ fused    ] K=%d vis=%d step %d: %d/%d costs bit-identical, |dS|/S %.3g, |du|/sigma %.3g\n", K,
                  vis, step, identical, K, worst, du);
      EXPECT_LT(worst, 1e-9) << "step " << step;
      EXPECT_GE(identical, K * 99 / 100) << "step " << step;
      EXPECT_LT(du, 1e-4) << "step " << step;
      EXPECT_EQ(plain->diagnostics().rejected, fused->diagnostics().rejected);
      if (vis > 0) {
        int na = 0, nb = 0;
        const float* ra = plain->rollout_states(&na);
        const float* rb = fused->rollout_states(&nb);
        ASSERT_EQ(na, vis);
        ASSERT_EQ(nb, vis);
        ASSERT_TRUE(ra && rb);
        double wx = 0;
        for (int i = 0; i < vis * (T + 1) * 12; ++i)
          wx = std::max(wx, std::abs(double(ra[i]) - double(rb[i])) / (1.0 + std::abs(double(ra[i]))));
        EXPECT_LT(wx, 1e-5) << "recorded rollouts, step " << step;
      }
      plain->shift();
      fused->shift();
      x0[0] += 0.01f;
    }
  }
}

// The public comparison task's pipeline (config/bench_diff_drive_task.yaml):
// diff_drive_wheels, Gaussian noise, goal and goal_angle (the ground critics)
// and obstacles on the three-square costmap; here goal_angle with cost_power 2
// (its per-step costs need the rollout's total first) and the squares
// lethal (so that rollouts collide). `path_critics`:
// path_align (cost_power 2) and path_follow instead of goal_angle (they read
// the reference path on the device).
Pipeline diff_drive_task(int K, int T, bool path_critics = false) {
  Pipeline p;
  InitContext ctx;
  ctx.rollouts = K;
  ctx.horizon = T;
  ctx.dt = 0.02;
  p.dyn = make<Dynamics>("diff_drive_wheels", PluginKind::kDynamics,
                         {{"wheel_radius", 1.0}, {"track_width", 1.0}, {"wheel_speed_min", -0.35},
                          {"wheel_speed_max", 0.5}},
                         ctx, "dynamics");
  if (!p.dyn) return p;
  ctx.dynamics = p.dyn.get();
  p.sampler = make<Sampler>("gaussian", PluginKind::kSampler, {{"sigma", std::vector<double>{0.2, 0.2}}}, ctx,
                            "sampler");
  auto goal = make<Cost>("goal", PluginKind::kCost,
                         {{"cost_weight", 5.0}, {"cost_power", std::int64_t(1)}, {"threshold_to_consider", 1000.0}},
                         ctx, "costs.goal");
  auto angle = path_critics
                   ? make<Cost>("path_align", PluginKind::kCost,
                                {{"cost_power", std::int64_t(2)}, {"offset_from_furthest", std::int64_t(4)}}, ctx,
                                "costs.path_align")
                   : make<Cost>("goal_angle", PluginKind::kCost,
                                {{"cost_weight", 5.0}, {"cost_power", std::int64_t(2)},
                                 {"threshold_to_consider", 1000.0}},
                                ctx, "costs.goal_angle");
  auto obstacles = make<Cost>(
      "obstacles", PluginKind::kCost,
      {{"map_file", std::string(MPPI_TEST_SOURCE_DIR) + "/config/maps/comparison_costmap.yaml"},
       {"map_values", std::string("cost")}, {"use_map", false}, {"trajectory_weight", 20.0},
       {"inflation_radius", 0.1}, {"cost_scaling_factor", 1.0}, {"repulsion_weight", 0.0},
       {"critical_weight", 20.0}, {"collision_margin_distance", 0.0}, {"near_goal_distance", 0.5},
       {"consider_footprint", false}, {"inscribed_radius", 0.0}, {"circumscribed_radius", 0.226274},
       {"lethal_threshold", std::int64_t(250)}},  // the task's 254: its squares (250) never collide
      ctx, "costs.obstacles");
  if (!goal || !angle || !obstacles) {
    p.dyn.reset();
    return p;
  }
  p.costs.push_back({goal, 1.0});
  p.costs.push_back({angle, 0.5});
  if (path_critics) {
    auto follow = make<Cost>("path_follow", PluginKind::kCost, {{"offset_from_furthest", std::int64_t(5)}}, ctx,
                             "costs.path_follow");
    if (!follow) {
      p.dyn.reset();
      return p;
    }
    p.costs.push_back({follow, 2.0});
  }
  p.costs.push_back({obstacles, 1.0});
  return p;
}

// The start of cycle `step`: heading +x, 1.5 cm short of the square at
// (6.0 .. 6.3, 5.0 .. 5.3) (the rollouts move a few centimetres from a
// standstill: about half of them collide).
float diff_drive_start_x(int step) { return 5.985f + 0.002f * static_cast<float>(step); }

// A straight path from (1, 1) to the goal, a pose every 5 cm.
std::vector<mppi::Pose> diff_drive_path() {
  std::vector<mppi::Pose> path;
  const double yaw = std::atan2(9.0, 9.0);
  for (int i = 0; i <= 254; ++i) {
    const double d = 0.05 * i;
    path.push_back(mppi::Pose::from_yaw({1.0 + d * std::cos(yaw), 1.0 + d * std::sin(yaw), 0.0}, yaw));
  }
  return path;
}

Reference diff_drive_goal() {
  Reference r;
  r.goal.position = {10.0, 10.0, 0.0};
  r.goal.orientation = mppi::Pose::from_yaw({10, 10, 0}, 0.0).orientation;
  r.goal_orientation = true;
  r.speed_limit = 0.5;
  return r;
}

ControllerSettings diff_drive_settings(BackendChoice backend, int K, int T) {
  ControllerSettings s = settings(backend, K, T, 1.0);
  s.nu = 1.0;
  s.control_cost_scale = 1.0;  // the control terms are part of the totals (inline in the fused path)
  return s;
}

// controller.cuda_fuse_costs: the ground dynamics projecting, rolling out and
// evaluating the two critics and obstacles in one kernel must give the
// separate kernels' numbers bit for bit: K = 2001 (staged totals, K not a
// multiple of the block; once more with path_align and path_follow), 9001
// (totals with the control terms inline; recorded rollouts) and 16500
// (cuda_fusion auto: the sampler writes v itself; larger blocks), the robot
// started next to a square so that rollouts collide.
TEST(CudaBackend, FusedCostsGiveTheSeparateKernelsResults) {
  REQUIRE_DEVICE();
  const int T = 100;
  const std::vector<mppi::Pose> path = diff_drive_path();
  for (int K : {2001, 9001, 16500, -2001}) {
    // -2001: K = 2001 with path_align and path_follow over a reference path.
    const bool with_path = K < 0;
    K = std::abs(K);
    Pipeline pa = diff_drive_task(K, T, with_path), pb = diff_drive_task(K, T, with_path);
    ASSERT_TRUE(pa.dyn && pb.dyn);
    ControllerSettings sa = diff_drive_settings(BackendChoice::kCuda, K, T);
    if (K == 9001) sa.visualize_rollouts = 7;  // the recorded states of the fused kernel
    ControllerSettings sb = sa;
    sb.cuda_fuse_costs_max_rollouts = 1 << 20;  // the fused kernel at every K of the test
    sa.cuda_fuse_costs = false;
    CaptureLogger la, lb;
    auto plain = create(sa, pa, &la);
    auto fused = create(sb, pb, &lb);
    ASSERT_TRUE(plain && fused);
    bool engaged = false, separate = true;
    for (const auto& l : lb.lines) engaged |= l.find("rollout with every cost in one kernel on") != std::string::npos;
    for (const auto& l : la.lines) separate &= l.find("rollout with every cost in one kernel on") == std::string::npos;
    EXPECT_TRUE(engaged) << "K=" << K << ": the fused rollout with costs was not used";
    EXPECT_TRUE(separate) << "K=" << K << ": cuda_fuse_costs false still fused";
    Reference ref = diff_drive_goal();
    if (with_path) {
      ref.path = path.data();
      ref.path_size = static_cast<int>(path.size());
      ref.path_version = 1;
    }
    plain->set_reference(ref);
    fused->set_reference(ref);
    int collided = 0;
    for (int step = 0; step < 4; ++step) {
      const float x0[3] = {diff_drive_start_x(step), 5.15f, 0.0f};
      const float* ca = plain->iterate(x0);
      const float* cb = fused->iterate(x0);
      ASSERT_EQ(ca[0], cb[0]) << "K=" << K << " step " << step;
      ASSERT_EQ(ca[1], cb[1]) << "K=" << K << " step " << step;
      const std::vector<double> sa_ = plain->costs(), sb_ = fused->costs();
      int identical = 0;
      for (int k = 0; k < K; ++k) {
        identical += sa_[k] == sb_[k];
        collided += sa_[k] > 1e5;
      }
      std::printf("[ fused    ] diff drive K=%d%s step %d: %d/%d costs bit-identical, min cost %.6g\n", K,
                  with_path ? " (path critics)" : "", step, identical, K, plain->diagnostics().min_cost);
      EXPECT_EQ(identical, K) << "K=" << K << " step " << step;
      const float* ua = plain->nominal_controls();
      const float* ub = fused->nominal_controls();
      for (int i = 0; i < T * 2; ++i) ASSERT_EQ(ua[i], ub[i]) << "K=" << K << " step " << step << " element " << i;
      EXPECT_EQ(plain->diagnostics().min_cost, fused->diagnostics().min_cost);
      EXPECT_EQ(plain->diagnostics().effective_sample_size, fused->diagnostics().effective_sample_size);
      EXPECT_GT(plain->diagnostics().min_cost, 0.0) << "the costs score nothing";
      if (sa.visualize_rollouts > 0) {
        int na = 0, nb = 0;
        const float* ra = plain->rollout_states(&na);
        const float* rb = fused->rollout_states(&nb);
        ASSERT_EQ(na, sa.visualize_rollouts);
        ASSERT_EQ(nb, sa.visualize_rollouts);
        ASSERT_TRUE(ra && rb);
        for (int i = 0; i < na * (T + 1) * plain->nx(); ++i) ASSERT_EQ(ra[i], rb[i]) << "recorded state " << i;
      }
      plain->shift();
      fused->shift();
    }
    std::printf("[ fused    ] diff drive K=%d: %d colliding rollouts over the 4 steps\n", K, collided);
    EXPECT_GT(collided, 0) << "K=" << K << ": no rollout collided (the collision path is not exercised)";
  }
}

// The fused rollout with costs against the CPU backend (the comparison
// task's pipeline, K = 2048).
TEST(CudaBackend, FusedCostsAgreeWithTheCpuBackend) {
  REQUIRE_DEVICE();
  const int K = 2048, T = 100;
  Pipeline pc = diff_drive_task(K, T), pg = diff_drive_task(K, T);
  ASSERT_TRUE(pc.dyn && pg.dyn);
  auto cpu = create(diff_drive_settings(BackendChoice::kCpu, K, T), pc);
  CaptureLogger log;
  auto gpu = create(diff_drive_settings(BackendChoice::kCuda, K, T), pg, &log);
  ASSERT_TRUE(cpu && gpu);
  bool engaged = false;
  for (const auto& l : log.lines) engaged |= l.find("rollout with every cost in one kernel on") != std::string::npos;
  EXPECT_TRUE(engaged) << "the fused rollout with costs was not used";
  const Reference ref = diff_drive_goal();
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  for (int step = 0; step < 3; ++step) {
    const float x0[3] = {diff_drive_start_x(step), 5.15f, 0.0f};
    cpu->iterate(x0);
    gpu->iterate(x0);
    const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
    std::vector<double> rel(K);
    double worst = 0;
    int collide_c = 0, collide_g = 0;
    for (int k = 0; k < K; ++k) {
      rel[k] = std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k]));
      if (sc[k] < 1e5) worst = std::max(worst, rel[k]);
      collide_c += sc[k] >= 1e5;
      collide_g += sg[k] >= 1e5;
    }
    std::nth_element(rel.begin(), rel.begin() + K / 2, rel.end());
    const double du = max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 2, {0.2, 0.2});
    std::printf("[ fused    ] diff drive K=%d step %d vs cpu: |dS|/S %.3g (median %.3g), |du|/sigma %.3g, "
                "colliding %d/%d\n",
                K, step, worst, rel[K / 2], du, collide_c, collide_g);
    EXPECT_LT(rel[K / 2], 1e-6) << "step " << step;
    EXPECT_LT(worst, 1e-4) << "step " << step;
    EXPECT_LE(std::abs(collide_c - collide_g), K / 100) << "step " << step;
    EXPECT_LT(du, 1e-3) << "step " << step;
    cpu->shift();
    gpu->shift();
  }
}

// The separate-kernel path (K < 16384) draws the next replay's noise on a
// side branch of the graph; drawing it in the chain (controller.cuda_presample
// false) must
// give the same numbers bit for bit, from the first replay (noise drawn
// before the graph) on.
TEST(CudaBackend, NoiseDrawnAheadGivesTheSameNumbers) {
  REQUIRE_DEVICE();
  const int K = 2700, T = 150;
  Pipeline pa = quadrotor(K, T, "history"), pb = quadrotor(K, T, "history");
  const ControllerSettings st = settings(BackendChoice::kCuda, K, T, 1000.0);
  auto ahead = create(st, pa);
  ControllerSettings in_chain = st;
  in_chain.cuda_presample = false;
  auto chain = create(in_chain, pb);
  ASSERT_TRUE(ahead && chain);
  float x0[12] = {0, 0, 2.0f, 0, 0, 0.1f, 0.5f, 0, 0, 0, 0, 0};
  expect_identical_cycles(*ahead, *chain, goal_ref(8.0, 2.0, 3.0), K, T, x0, 4, 0.01f, "ahead");
}

// At K >= 16384 (cuda_fusion auto: the fused kernels) against the CPU backend.
TEST(CudaBackend, FusedPathAgreesWithTheCpuBackendAtLargeK) {
  REQUIRE_DEVICE();
  const int K = 20000, T = 150;
  Pipeline pc = quadrotor(K, T, "mirror"), pg = quadrotor(K, T, "mirror");
  ControllerSettings sc = settings(BackendChoice::kCpu, K, T, 1000.0), sg = settings(BackendChoice::kCuda, K, T, 1000.0);
  sc.threads = 0;
  auto cpu = create(sc, pc);
  auto gpu = create(sg, pg);
  ASSERT_TRUE(cpu && gpu);
  const Reference ref = goal_ref(8.0, 2.0, 3.0);
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  float x0[12] = {0, 0, 2.0f, 0, 0, 0.1f, 0.5f, 0, 0, 0, 0, 0};
  cpu->iterate(x0);
  gpu->iterate(x0);
  const std::vector<double> sc_ = cpu->costs(), sg_ = gpu->costs();
  std::vector<double> rel(K);
  double worst = 0;
  for (int k = 0; k < K; ++k) {
    rel[k] = std::abs(sc_[k] - sg_[k]) / (1.0 + std::abs(sc_[k]));
    if (sc_[k] < 1e5) worst = std::max(worst, rel[k]);
  }
  std::nth_element(rel.begin(), rel.begin() + K / 2, rel.end());
  const double du =
      max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 4, mppi_cuda_test::paper_sigma());
  std::printf("[ fused    ] K=%d vs cpu: |dS|/S %.3g (median %.3g), |du|/sigma %.3g\n", K, worst, rel[K / 2], du);
  EXPECT_LT(rel[K / 2], 1e-4);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(du, 1e-3);
}

TEST(CudaBackend, GraphReplayMatchesUngraphedPath) {
  REQUIRE_DEVICE();
  const int K = 1000, T = 120;
  Pipeline pa = quadrotor(K, T, "history"), pb = quadrotor(K, T, "history");
  auto graphed = create(settings(BackendChoice::kCuda, K, T, 0.02), pa);
  ControllerSettings ungraphed = settings(BackendChoice::kCuda, K, T, 0.02);
  ungraphed.cuda_graph = false;
  auto plain = create(ungraphed, pb);
  ASSERT_TRUE(graphed && plain);
  float x0[12] = {0, 0, 1.5f, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  expect_identical_cycles(*graphed, *plain, goal_ref(5.0, 0.0, 2.0), K, T, x0, 6, 0.02f, "graph");
}

// The map lives on the device; a change made between two iterations must be
// seen by the second one once map_changed() says so (only the changed cells
// are uploaded, and only then).
TEST(CudaBackend, MapUpdateIsSeenByTheNextIteration) {
  REQUIRE_DEVICE();
  const int K = 512, T = 40;
  Pipeline p = quadrotor(K, T, "mirror");
  auto gpu = create(settings(BackendChoice::kCuda, K, T, 0.02), p);
  ASSERT_TRUE(gpu);
  gpu->set_reference(goal_ref(3.0, 0.0, 2.0));
  const float x0[12] = {0.2f, 0.3f, 2.1f, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  gpu->iterate(x0);
  EXPECT_LT(gpu->diagnostics().min_cost, 1e8) << "free start cell";
  int ix, iy, iz;
  ASSERT_TRUE(p.map->world_to_index(0.2, 0.3, 2.1, &ix, &iy, &iz));
  p.map->set(ix, iy, iz, Cell::kOccupied);  // every rollout starts inside it now
  gpu->iterate(x0);
  EXPECT_LT(gpu->diagnostics().min_cost, 1e8) << "uploaded without map_changed()";
  gpu->map_changed();
  gpu->iterate(x0);
  EXPECT_GE(gpu->diagnostics().min_cost, 1e8) << "the occupied cell was not seen";
  p.map->set(ix, iy, iz, Cell::kFree);
  gpu->map_changed();
  gpu->iterate(x0);
  EXPECT_LT(gpu->diagnostics().min_cost, 1e8) << "the freed cell was not seen";
}

// A cost whose device half only copies what the core hands it - the reference
// path (DeviceBatch::path) and the IterationBlock - into its own buffers,
// from inside the graph (captured copies; it adds nothing to the costs).
class PathProbe final : public Cost, public CostCuda {
 public:
  ~PathProbe() override {
    if (path_) cudaFree(path_);
    if (iter_) cudaFree(iter_);
  }
  void running_cost(const BatchView<const float>& x, const BatchView<const float>&, float* out,
                    int stride) const override {
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) out[t * stride + l] = 0.f;
  }
  CostCuda* cuda() override { return this; }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    capacity_ = b.path_capacity;
    if (!b.path || capacity_ <= 0) {
      *error = "no device path";
      return false;
    }
    if (cudaMalloc(&path_, sizeof(float) * 4 * capacity_) != cudaSuccess ||
        cudaMalloc(&iter_, sizeof(IterationBlock)) != cudaSuccess) {
      *error = "probe buffers";
      return false;
    }
    return true;
  }
  void enqueue_cost(const DeviceBatch& b, const float*, const float*, double, double*, double*,
                    CudaStream stream) override {
    auto s = static_cast<cudaStream_t>(stream);
    cudaMemcpyAsync(path_, b.path, sizeof(float) * 4 * capacity_, cudaMemcpyDeviceToDevice, s);
    cudaMemcpyAsync(iter_, b.iter, sizeof(IterationBlock), cudaMemcpyDeviceToDevice, s);
  }
  /// What the last replay saw: the path buffer (capacity x 4 floats) and the reference's path_size.
  std::vector<float> path(int* size) const {
    std::vector<float> out(static_cast<std::size_t>(capacity_) * 4);
    IterationBlock it{};
    cudaMemcpy(out.data(), path_, sizeof(float) * out.size(), cudaMemcpyDeviceToHost);
    cudaMemcpy(&it, iter_, sizeof it, cudaMemcpyDeviceToHost);
    *size = it.reference.path_size;
    return out;
  }

 private:
  int capacity_ = 0;
  float* path_ = nullptr;
  IterationBlock* iter_ = nullptr;
};

// Reference::path reaches the device (DeviceBatch::path) when its path_version
// changes: the first reference_path_capacity poses as x, y, z, yaw, path_size
// clipped to the capacity and the clipping counted.
TEST(CudaBackend, ReferencePathReachesTheDeviceWhenItsVersionChanges) {
  REQUIRE_DEVICE();
  const int K = 64, T = 10;
  Pipeline p = double_integrator(K, T, false);
  auto probe = std::make_shared<PathProbe>();
  p.costs.push_back({probe, 1.0});
  ControllerSettings s = settings(BackendChoice::kCuda, K, T, 1.0);
  s.reference_path_capacity = 4;
  auto gpu = create(s, p);
  ASSERT_TRUE(gpu);
  std::vector<Pose> poses;
  for (int i = 0; i < 6; ++i) poses.push_back(Pose::from_yaw({1.0 + i, 2.0 * i, 0.5}, 0.1 * i));
  Reference ref = goal_ref(1.0, 1.0, 0.0);
  ref.path = poses.data();
  ref.path_size = 3;
  ref.path_version = 1;
  gpu->set_reference(ref);
  const float x0[4] = {0, 0, 0, 0};
  gpu->iterate(x0);
  int size = -1;
  std::vector<float> d = probe->path(&size);
  EXPECT_EQ(size, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d[4 * i + 0], static_cast<float>(poses[i].position[0])) << i;
    EXPECT_EQ(d[4 * i + 1], static_cast<float>(poses[i].position[1])) << i;
    EXPECT_EQ(d[4 * i + 2], static_cast<float>(poses[i].position[2])) << i;
    EXPECT_NEAR(d[4 * i + 3], 0.1f * i, 1e-6f) << i;
  }
  EXPECT_EQ(gpu->diagnostics().path_truncated, 0u);
  // Longer than the capacity: the first 4 poses, counted once.
  ref.path_size = 6;
  ref.path_version = 2;
  gpu->set_reference(ref);
  gpu->iterate(x0);
  gpu->set_reference(ref);  // the same version again: nothing staged
  gpu->iterate(x0);
  d = probe->path(&size);
  EXPECT_EQ(size, 4);
  EXPECT_EQ(d[4 * 3 + 0], static_cast<float>(poses[3].position[0]));
  EXPECT_EQ(gpu->diagnostics().path_truncated, 1u);
  // Same version, other poses: the device keeps what it has.
  poses[0].position[0] = -7.0;
  gpu->set_reference(ref);
  gpu->iterate(x0);
  d = probe->path(&size);
  EXPECT_EQ(d[0], 1.f);
  // No path.
  ref.path = nullptr;
  ref.path_size = 0;
  ref.path_version = 3;
  gpu->set_reference(ref);
  gpu->iterate(x0);
  probe->path(&size);
  EXPECT_EQ(size, 0);
}

// A short closed loop (2 s at 50 Hz) on both backends with the same plant:
// the trajectories stay within a centimetre.
TEST(CudaBackend, ClosedLoopStaysWithinCentimetres) {
  REQUIRE_DEVICE();
  const int K = 1024, T = 50;
  Pipeline pc = double_integrator(K, T, true), pg = double_integrator(K, T, true);
  auto cpu = create(settings(BackendChoice::kCpu, K, T, 1.0), pc);
  auto gpu = create(settings(BackendChoice::kCuda, K, T, 1.0), pg);
  ASSERT_TRUE(cpu && gpu);
  const Reference ref = goal_ref(1.5, 1.0, 0.0);
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  float xc[4] = {0, 0, 0, 0}, xg[4] = {0, 0, 0, 0};
  double worst = 0;
  for (int step = 0; step < 100; ++step) {
    const float* uc = cpu->iterate(xc);
    const float* ug = gpu->iterate(xg);
    float nc[4], ng[4];
    pc.dyn->step({xc, 1, 4, 1, 1}, {uc, 1, 2, 1, 1}, 0.02f, {nc, 1, 4, 1, 1});
    pg.dyn->step({xg, 1, 4, 1, 1}, {ug, 1, 2, 1, 1}, 0.02f, {ng, 1, 4, 1, 1});
    cpu->shift();
    gpu->shift();
    std::copy(nc, nc + 4, xc);
    std::copy(ng, ng + 4, xg);
    worst = std::max(worst, std::hypot(double(xc[0] - xg[0]), double(xc[1] - xg[1])));
  }
  std::printf("[ closed   ] 100 steps: final cpu (%.3f, %.3f) gpu (%.3f, %.3f), worst gap %.3g m\n", xc[0], xc[1],
              xg[0], xg[1], worst);
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(std::hypot(xc[0] - 1.5, xc[1] - 1.0), std::hypot(1.5, 1.0) - 0.05) << "the loop should approach the goal";
}

}  // namespace

namespace {

// The paper's problem in closed loop (K = 2700, T = 150, lambda = 0.02) for
// 2 s on both backends, each driving its own copy of the plant (the CPU
// model): the two flights stay within centimetres.
TEST(CudaBackend, QuadrotorClosedLoopPaperSettingsStaysWithinCentimetres) {
  REQUIRE_DEVICE();
  const int K = 2700, T = 150;
  Pipeline pc = quadrotor(K, T, "mirror"), pg = quadrotor(K, T, "mirror");
  auto cpu = create(settings(BackendChoice::kCpu, K, T, 0.02), pc);
  auto gpu = create(settings(BackendChoice::kCuda, K, T, 0.02), pg);
  ASSERT_TRUE(cpu && gpu);
  const Reference ref = goal_ref(6.0, 1.0, 2.5);
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  float xc[12] = {0, 0, 2.0f, 0, 0, 0.3f, 0, 0, 0, 0, 0, 0};
  float xg[12];
  std::copy(xc, xc + 12, xg);
  double worst = 0;
  int identical_steps = 0;
  bool still_identical = true;
  for (int step = 0; step < 100; ++step) {
    const float* uc = cpu->iterate(xc);
    const float* ug = gpu->iterate(xg);
    float nc[12 * 32], ng[12 * 32], bc[12 * 32], bg[12 * 32], vc[4 * 32], vg[4 * 32];
    for (int i = 0; i < 12; ++i)
      for (int l = 0; l < 32; ++l) { bc[i * 32 + l] = xc[i]; bg[i * 32 + l] = xg[i]; }
    for (int j = 0; j < 4; ++j)
      for (int l = 0; l < 32; ++l) { vc[j * 32 + l] = uc[j]; vg[j * 32 + l] = ug[j]; }
    pc.dyn->step({bc, 1, 12, 32, 32}, {vc, 1, 4, 32, 32}, 0.02f, {nc, 1, 12, 32, 32});
    pg.dyn->step({bg, 1, 12, 32, 32}, {vg, 1, 4, 32, 32}, 0.02f, {ng, 1, 12, 32, 32});
    for (int i = 0; i < 12; ++i) { xc[i] = nc[i * 32]; xg[i] = ng[i * 32]; }
    cpu->shift();
    gpu->shift();
    const double gap = std::sqrt(double(xc[0] - xg[0]) * (xc[0] - xg[0]) + double(xc[1] - xg[1]) * (xc[1] - xg[1]) +
                                 double(xc[2] - xg[2]) * (xc[2] - xg[2]));
    still_identical &= gap == 0.0;
    identical_steps += still_identical;
    worst = std::max(worst, gap);
  }
  std::printf("[ closed   ] quadrotor 2 s: cpu (%.3f, %.3f, %.3f) gpu (%.3f, %.3f, %.3f), worst gap %.3g m, "
              "identical for %d steps\n",
              xc[0], xc[1], xc[2], xg[0], xg[1], xg[2], worst, identical_steps);
  EXPECT_LT(worst, 0.05);
}

}  // namespace

namespace {

// controller.iterations = 3: three updates per control step, each with its
// own noise counter (one IterationBlock per update in the graph).
TEST(CudaBackend, IterationParityWithSeveralUpdatesPerStep) {
  REQUIRE_DEVICE();
  const int K = 500, T = 40;
  Pipeline pc = double_integrator(K, T, true), pg = double_integrator(K, T, true);
  ControllerSettings sc = settings(BackendChoice::kCpu, K, T, 1.0), sg = settings(BackendChoice::kCuda, K, T, 1.0);
  sc.iterations = sg.iterations = 3;
  auto cpu = create(sc, pc);
  auto gpu = create(sg, pg);
  ASSERT_TRUE(cpu && gpu);
  const Reference ref = goal_ref(-1.0, 2.0, 0.0);
  cpu->set_reference(ref);
  gpu->set_reference(ref);
  const float x0[4] = {0.5f, 0.f, 0.f, 0.1f};
  for (int step = 0; step < 3; ++step) {
    cpu->iterate(x0);
    gpu->iterate(x0);
    EXPECT_EQ(cpu->diagnostics().iteration, gpu->diagnostics().iteration);
    const double du = max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 2, {1.0, 0.5});
    EXPECT_LT(du, 1e-3) << "step " << step;
    cpu->shift();
    gpu->shift();
  }
}

}  // namespace

namespace {

// controller.visualize_rollouts: the states gathered on the device inside the
// graph (copied to pinned memory on request) are the CPU backend's recorded
// rollouts to rounding, for the same rollout indices (several updates per step,
// K not a multiple of 32, and every rollout when N = K).
TEST(CudaBackend, RecordedRolloutsMatchTheCpuBackend) {
  REQUIRE_DEVICE();
  const std::vector<std::pair<int, int>> cases = {{1000, 7}, {97, 97}};  // K, N
  for (auto [K, N] : cases) {
    const int T = 40, nx = 4;
    Pipeline pc = double_integrator(K, T, true), pg = double_integrator(K, T, true);
    ControllerSettings sc = settings(BackendChoice::kCpu, K, T, 1.0), sg = settings(BackendChoice::kCuda, K, T, 1.0);
    sc.iterations = sg.iterations = 2;
    sc.visualize_rollouts = sg.visualize_rollouts = N;
    auto cpu = create(sc, pc);
    auto gpu = create(sg, pg);
    ASSERT_TRUE(cpu && gpu);
    ASSERT_EQ(gpu->backend(), Backend::kCuda);
    const Reference ref = goal_ref(1.0, -2.0, 0.0);
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    const float x0[4] = {0.2f, -0.1f, 0.3f, 0.0f};
    for (int step = 0; step < 3; ++step) {
      cpu->iterate(x0);
      gpu->iterate(x0);
      int nc = -1, ng = -1;
      const float* rc = cpu->rollout_states(&nc);
      const float* rg = gpu->rollout_states(&ng);
      ASSERT_EQ(nc, N);
      ASSERT_EQ(ng, N);
      ASSERT_TRUE(rc && rg);
      double worst = 0;
      for (int i = 0; i < N * (T + 1) * nx; ++i)
        worst = std::max(worst, std::abs(double(rc[i]) - double(rg[i])) / (1.0 + std::abs(double(rc[i]))));
      EXPECT_LT(worst, 1e-4) << "K=" << K << " N=" << N << " step " << step;
      for (int r = 0; r < N; ++r) EXPECT_EQ(rg[r * (T + 1) * nx], x0[0]) << "rollout " << r << " starts at x0";
      std::printf("[ record   ] double integrator K=%d N=%d step %d: max rel |dx| %.3g\n", K, N, step, worst);
      cpu->shift();
      gpu->shift();
    }
  }
  // Off: nothing gathered, null and 0.
  Pipeline p = double_integrator(64, 10, false);
  auto off = create(settings(BackendChoice::kCuda, 64, 10, 1.0), p);
  ASSERT_TRUE(off);
  const float x0[4] = {0, 0, 0, 0};
  off->iterate(x0);
  int n = -1;
  EXPECT_EQ(off->rollout_states(&n), nullptr);
  EXPECT_EQ(n, 0);
}

}  // namespace

namespace {

// controller.temperature: adaptive. The device bisects log lambda as the CPU
// does (block sums instead of rollout-order sums): the same lambda to the
// bisection's resolution, the same ESS and sequence to rounding, on the
// staged path (small K, the totals' last block), the separate temperature
// kernel (large K) and the fused kernels (K >= 16384), from a fixed lambda
// that would collapse the weights.
TEST(CudaBackend, AdaptiveTemperatureParity) {
  REQUIRE_DEVICE();
  const std::vector<std::pair<int, int>> sizes = {{300, 30}, {10000, 20}, {20000, 10}};
  for (auto [K, T] : sizes) {
    Pipeline pc = double_integrator(K, T, true), pg = double_integrator(K, T, true);
    ControllerSettings sc = settings(BackendChoice::kCpu, K, T, 1e-4), sg = settings(BackendChoice::kCuda, K, T, 1e-4);
    for (ControllerSettings* s : {&sc, &sg}) {
      s->temperature = Temperature::kAdaptive;
      s->ess_target = 0.05;
      s->iterations = 2;
    }
    auto cpu = create(sc, pc);
    auto gpu = create(sg, pg);
    ASSERT_TRUE(cpu && gpu);
    const Reference ref = goal_ref(2.0, -1.0, 0.0);
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    const float x0[4] = {0.f, 0.f, 0.3f, -0.2f};
    for (int step = 0; step < 2; ++step) {
      cpu->iterate(x0);
      gpu->iterate(x0);
      const OptimizerDiagnostics &dc = cpu->diagnostics(), &dg = gpu->diagnostics();
      EXPECT_NEAR(dg.lambda, dc.lambda, 1e-4 * dc.lambda) << "K=" << K << " step " << step;
      EXPECT_GE(dg.effective_sample_size, 0.05 * K * (1 - 1e-6)) << "K=" << K;
      EXPECT_NEAR(dg.effective_sample_size, dc.effective_sample_size, 1e-3 * dc.effective_sample_size);
      const double du = max_scaled_diff(cpu->nominal_controls(), gpu->nominal_controls(), T, 2, {1.0, 0.5});
      EXPECT_LT(du, 1e-3) << "K=" << K << " step " << step;
      std::printf("[ parity   ] adaptive temperature K=%d T=%d: lambda %.6g / %.6g, ESS %.2f / %.2f, |du|/sigma %.3g\n",
                  K, T, dc.lambda, dg.lambda, dc.effective_sample_size, dg.effective_sample_size, du);
      cpu->shift();
      gpu->shift();
    }
  }
}

}  // namespace
