// The parameterisations' device halves against their CPU code: the map
// theta -> u, the control cost and the shift on random data (the same
// floats), and full optimizer iterations with each parameterisation on the
// CPU and the CUDA backend (costs, weights, the nominal sequence and the
// command over several control cycles with shift()). Plugins are the real
// ones, loaded by the registry from the build tree; every test skips
// visibly without a device.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/cuda_device.hpp"
#include "common/registry_options.hpp"
#include "cuda_test_plugins.hpp"
#include "cuda_test_util.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/parameterization.hpp"
#include "mppi/registry.hpp"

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

struct Variant {
  const char* tag;
  const char* plugin;
  Params params;
};

// Every parameterisation the basic library offers, with non-trivial settings
// for nu controls (smooth: one weight per channel, the third one 0).
std::vector<Variant> variants(int nu) {
  std::vector<double> w = {0.5, 2.0, 0.0, 1.0};
  w.resize(static_cast<std::size_t>(nu), 1.0);
  return {
      {"direct", "direct", {}},
      {"smooth", "smooth", {{"smoothness", w}}},
      {"spline linear", "spline", {{"knots", std::int64_t(7)}, {"interpolation", std::string("linear")}}},
      {"spline cubic", "spline", {{"knots", std::int64_t(7)}, {"interpolation", std::string("cubic")}}},
  };
}

std::shared_ptr<Parameterization> make_par(const Variant& v, int T, int nu, float dt) {
  InitContext ctx;
  ctx.horizon = T;
  ctx.dt = dt;
  auto p = make<Parameterization>(v.plugin, PluginKind::kParameterization, v.params, ctx, "parameterization");
  if (!p) return nullptr;
  std::string err;
  EXPECT_TRUE(p->bind(T, nu, dt, &err)) << v.tag << ": " << err;
  return p;
}

template <class T>
T* to_device(const std::vector<T>& h) {
  T* d = nullptr;
  EXPECT_EQ(cudaMalloc(&d, sizeof(T) * h.size()), cudaSuccess);
  EXPECT_EQ(cudaMemcpy(d, h.data(), sizeof(T) * h.size(), cudaMemcpyHostToDevice), cudaSuccess);
  return d;
}

template <class T>
std::vector<T> to_host(const T* d, std::size_t n) {
  std::vector<T> h(n);
  EXPECT_EQ(cudaMemcpy(h.data(), d, sizeof(T) * n, cudaMemcpyDeviceToHost), cudaSuccess);
  return h;
}

// Worst |a - b| / (1 + |a|) and the count of identical elements.
template <class T>
double worst_rel(const std::vector<T>& a, const std::vector<T>& b, long* identical) {
  double w = 0;
  *identical = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    w = std::max(w, std::abs(double(a[i]) - double(b[i])) / (1.0 + std::abs(double(a[i]))));
    *identical += a[i] == b[i];
  }
  return w;
}

// ---------------------------------------------------------------------------

// to_controls(), control_cost() and shift() of the device half give the CPU's
// numbers on random theta, anchor and tail, at sizes that are not multiples
// of the block sizes (K 1000 of stride 1024, T 37, 3 controls).
TEST(ParameterizationCuda, MapControlCostAndShiftMatchTheCpu) {
  REQUIRE_DEVICE();
  const int K = 1000, S = 1024, T = 37, nu = 3;
  const float dt = 0.02f;
  for (const Variant& v : variants(nu)) {
    auto par = make_par(v, T, nu, dt);
    ASSERT_TRUE(par && par->cuda()) << v.tag;
    ParameterizationCuda* dev = par->cuda();
    const int P = par->steps();
    std::mt19937 rng(17);
    std::normal_distribution<float> nd(0.f, 1.f);
    std::vector<float> theta(static_cast<std::size_t>(P) * nu * S), anchor(nu), tail(nu);
    for (float& x : theta) x = 3.f * nd(rng);
    for (float& x : anchor) x = nd(rng);
    for (float& x : tail) x = nd(rng);
    std::vector<double> step(static_cast<std::size_t>(T) * S);
    for (double& x : step) x = std::abs(10.0 * nd(rng));

    // CPU: every lane of the stride.
    std::vector<float> u_cpu(static_cast<std::size_t>(T) * nu * S, 0.f);
    par->to_controls(BatchView<const float>{theta.data(), P, nu, S, S}, anchor.data(),
                     BatchView<float>{u_cpu.data(), T, nu, S, S});
    std::vector<double> step_cpu = step;
    par->control_cost(BatchView<const float>{u_cpu.data(), T, nu, S, S}, anchor.data(), step_cpu.data());
    std::vector<float> nominal(theta.begin(), theta.begin() + static_cast<std::size_t>(P) * nu);
    std::vector<float> shifted_cpu = nominal;
    par->shift(shifted_cpu.data(), tail.data());

    // GPU.
    DeviceBatch b;
    b.rollouts = K;
    b.stride = S;
    b.horizon = T;
    b.dt = dt;
    b.nu = nu;
    std::string err;
    ASSERT_TRUE(dev->prepare(b, &err)) << v.tag << ": " << err;
    float* d_theta = to_device(theta);
    float* d_anchor = to_device(anchor);
    float* d_tail = to_device(tail);
    float* d_nominal = to_device(nominal);
    double* d_step = to_device(step);
    float* d_u = nullptr;
    ASSERT_EQ(cudaMalloc(&d_u, sizeof(float) * u_cpu.size()), cudaSuccess);
    ASSERT_EQ(cudaMemset(d_u, 0xff, sizeof(float) * u_cpu.size()), cudaSuccess);  // NaNs where nothing is written
    dev->enqueue_to_controls(b, d_theta, d_anchor, d_u, nullptr);
    dev->enqueue_control_cost(b, d_u, d_anchor, d_step, nullptr);
    dev->enqueue_shift(d_nominal, d_tail, nullptr);
    ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess) << v.tag;
    const std::vector<float> u_gpu = to_host(d_u, u_cpu.size());
    const std::vector<double> step_gpu = to_host(d_step, step.size());
    const std::vector<float> shifted_gpu = to_host(d_nominal, nominal.size());
    for (void* p : {static_cast<void*>(d_theta), static_cast<void*>(d_anchor), static_cast<void*>(d_tail),
                    static_cast<void*>(d_nominal), static_cast<void*>(d_step), static_cast<void*>(d_u)})
      cudaFree(p);

    long same_u = 0, same_c = 0, same_s = 0;
    const double wu = worst_rel(u_cpu, u_gpu, &same_u);
    const double wc = worst_rel(step_cpu, step_gpu, &same_c);
    const double ws = worst_rel(shifted_cpu, shifted_gpu, &same_s);
    std::printf("[ par map  ] %-13s P=%d: u %ld/%zu identical (worst %.3g), control cost %ld/%zu (%.3g), shift "
                "%ld/%zu (%.3g)\n",
                v.tag, P, same_u, u_cpu.size(), wu, same_c, step.size(), wc, same_s, nominal.size(), ws);
    EXPECT_LT(wu, 1e-6) << v.tag;  // also fails on a NaN (an element left unwritten)
    EXPECT_LT(wc, 1e-12) << v.tag;
    EXPECT_LT(ws, 1e-6) << v.tag;
    EXPECT_EQ(same_s, static_cast<long>(nominal.size())) << v.tag;
    if (std::string(v.plugin) == "smooth") {
      long changed = 0;
      for (std::size_t i = 0; i < step.size(); ++i) changed += step_cpu[i] != step[i];
      EXPECT_GT(changed, 0) << "the smoothness cost added nothing";
    }
  }
}

// ---------------------------------------------------------------------------

ControllerSettings settings(BackendChoice backend, int K, int T, int iterations, TailInit tail) {
  ControllerSettings s;
  s.backend = backend;
  s.rollouts = K;
  s.horizon = T;
  s.dt = 0.02;
  s.lambda = 1.0;
  s.nu = 1000.0;
  s.seed = 11;
  s.threads = 2;
  s.iterations = iterations;
  s.tail_init = tail;
  return s;
}

// Planar double integrator, Gaussian noise, quadratic goal, SG smoother (as test_cuda_backend.cpp).
Pipeline double_integrator(int K, int T) {
  Pipeline p;
  InitContext ctx;
  ctx.rollouts = K;
  ctx.horizon = T;
  ctx.dt = 0.02;
  p.dyn = make<Dynamics>("double_integrator", PluginKind::kDynamics, {{"max_accel", 3.0}}, ctx, "dynamics");
  ctx.dynamics = p.dyn.get();
  p.sampler = make<Sampler>("gaussian", PluginKind::kSampler, {{"sigma", std::vector<double>{1.0, 0.5}}}, ctx,
                            "sampler");
  if (T >= 5)
    p.smoother = make<Smoother>("savitzky_golay", PluginKind::kSmoother,
                                {{"window", std::int64_t(5)}, {"order", std::int64_t(2)}}, ctx, "smoother");
  auto c = make<Cost>("quadratic_goal", PluginKind::kCost,
                      {{"q", std::vector<double>{1, 1, 0.1, 0.1}}, {"terminal_weight", 5.0},
                       {"reference_dims", std::int64_t(2)}},
                      ctx, "costs.goal");
  p.costs.push_back({c, 2.0});
  return p;
}

struct Case {
  int K, T, iterations;
  TailInit tail;
};

// Full optimizer iterations on both backends with each parameterisation: 4
// control cycles (iterate, then shift), at odd sizes, with one and two
// updates per cycle and each tail_init rule; the tolerances of the direct
// path's parity tests (test_cuda_backend.cpp: IterationParity...AtOddSizes
// for the first update, ...WithSeveralUpdatesPerStep for the sequence).
TEST(ParameterizationCuda, OptimizerIterationParityWithEachParameterization) {
  REQUIRE_DEVICE();
  const std::vector<Case> cases = {{257, 7, 1, TailInit::kNominal},
                                   {1000, 50, 2, TailInit::kRepeat},
                                   {2700, 150, 1, TailInit::kZero}};
  const std::vector<double> sigma = {1.0, 0.5};
  for (const Variant& v : variants(2)) {
    for (const Case& c : cases) {
      Pipeline pc = double_integrator(c.K, c.T), pg = double_integrator(c.K, c.T);
      PipelinePlugins ppc = pc.plugins(), ppg = pg.plugins();
      Variant vv = v;
      if (std::string(v.plugin) == "spline")  // at most one knot per step
        vv.params["knots"] = std::int64_t(std::min(7, c.T));
      ppc.parameterization = make_par(vv, c.T, 2, 0.02f);
      ppg.parameterization = make_par(vv, c.T, 2, 0.02f);
      ASSERT_TRUE(ppc.parameterization && ppg.parameterization);
      std::string err;
      auto cpu = Optimizer::create(settings(BackendChoice::kCpu, c.K, c.T, c.iterations, c.tail), ppc, &err);
      ASSERT_TRUE(cpu) << err;
      auto gpu = Optimizer::create(settings(BackendChoice::kCuda, c.K, c.T, c.iterations, c.tail), ppg, &err);
      ASSERT_TRUE(gpu) << v.tag << ": " << err;
      ASSERT_EQ(gpu->backend(), Backend::kCuda);
      Reference ref;
      ref.goal.position = {2.0, -1.0, 0.0};
      ref.speed_limit = 1.5;
      cpu->set_reference(ref);
      gpu->set_reference(ref);
      float x0[4] = {0.f, 0.f, 0.3f, -0.2f};
      for (int cycle = 0; cycle < 4; ++cycle) {
        const float* uc = cpu->iterate(x0);
        const float cmd_c[2] = {uc[0], uc[1]};
        const float* ug = gpu->iterate(x0);
        const std::vector<double> sc = cpu->costs(), sg = gpu->costs();
        double worst_s = 0;
        for (int k = 0; k < c.K; ++k) worst_s = std::max(worst_s, std::abs(sc[k] - sg[k]) / (1.0 + std::abs(sc[k])));
        const std::vector<double> wc = cpu->weights(), wg = gpu->weights();
        double worst_w = 0;
        for (int k = 0; k < c.K; ++k) worst_w = std::max(worst_w, std::abs(wc[k] - wg[k]));
        double du = 0;
        const float* nc = cpu->nominal_controls();
        const float* ng = gpu->nominal_controls();
        for (int t = 0; t < c.T; ++t)
          for (int j = 0; j < 2; ++j) du = std::max(du, std::abs(double(nc[t * 2 + j]) - ng[t * 2 + j]) / sigma[j]);
        std::printf("[ par iter ] %-13s K=%d T=%d I=%d cycle %d: |dS|/S %.3g, |dw| %.3g, |du|/sigma %.3g\n", v.tag,
                    c.K, c.T, c.iterations, cycle, worst_s, worst_w, du);
        // The first update starts from the same nominal and noise: the costs and
        // weights agree as closely as the direct path's (test_cuda_backend.cpp).
        // Later ones start from nominals that differ by the update's rounding
        // (its sums run in another order), which the weights amplify by S / lambda.
        const bool first = cycle == 0 && c.iterations == 1;
        EXPECT_LT(worst_s, first ? 1e-6 : 1e-4) << v.tag << " K=" << c.K << " T=" << c.T << " cycle " << cycle;
        EXPECT_LT(worst_w, first ? 1e-6 : 1e-3) << v.tag << " K=" << c.K << " T=" << c.T << " cycle " << cycle;
        EXPECT_LT(du, 1e-3) << v.tag << " K=" << c.K << " T=" << c.T << " cycle " << cycle;
        EXPECT_NEAR(ug[0], cmd_c[0], 1e-3) << v.tag << " cycle " << cycle;
        EXPECT_NEAR(ug[1], cmd_c[1], 1e-3) << v.tag << " cycle " << cycle;
        EXPECT_NEAR(cpu->diagnostics().effective_sample_size, gpu->diagnostics().effective_sample_size,
                    (first ? 1e-6 : 1e-3) * cpu->diagnostics().effective_sample_size)
            << v.tag << " cycle " << cycle;
        cpu->shift();
        gpu->shift();
        x0[0] += 0.01f;
      }
    }
  }
}

// The paper's quadrotor problem (K 2700, T 150, voxel map, SG 51) with
// `smooth` and cubic `spline`, three cycles; as the direct path's
// IterationParityQuadrotorNavigation: lambda raised so that ulp-level
// differences of sin/cos stay far below it, tumbling rollouts (S >= 1e5)
// left out of the worst case.
TEST(ParameterizationCuda, QuadrotorIterationParity) {
  REQUIRE_DEVICE();
  const int K = 2700, T = 150;
  const std::vector<Variant> vs = {
      {"smooth", "smooth", {{"smoothness", std::vector<double>{0.1}}}},
      {"spline cubic", "spline", {{"knots", std::int64_t(12)}, {"interpolation", std::string("cubic")}}}};
  for (const Variant& v : vs) {
    GridGeometry g;
    g.size = {20, 20, 20};
    g.resolution = {1.0, 1.0, 0.5};
    g.origin = {-10, -10, 0};
    Pipeline p[2];
    for (int i = 0; i < 2; ++i) {
      auto map = std::make_unique<VoxelGrid>(g, Cell::kFree);
      for (int iz = 0; iz < 20; ++iz)
        for (int iy = 0; iy < 20; iy += 3) map->set(13, iy, iz, Cell::kOccupied);
      std::string err;
      p[i] = mppi_cuda_test::quadrotor_pipeline(registry(), K, T, std::move(map), "mirror", &err);
      ASSERT_NE(p[i].dyn, nullptr) << err;
    }
    PipelinePlugins ppc = p[0].plugins(), ppg = p[1].plugins();
    ppc.parameterization = make_par(v, T, 4, 0.02f);
    ppg.parameterization = make_par(v, T, 4, 0.02f);
    ASSERT_TRUE(ppc.parameterization && ppg.parameterization);
    ControllerSettings s = settings(BackendChoice::kCpu, K, T, 1, TailInit::kNominal);
    s.lambda = 1000.0;
    std::string err;
    auto cpu = Optimizer::create(s, ppc, &err);
    ASSERT_TRUE(cpu) << err;
    s.backend = BackendChoice::kCuda;
    auto gpu = Optimizer::create(s, ppg, &err);
    ASSERT_TRUE(gpu) << err;
    Reference ref;
    ref.goal.position = {8.0, 2.0, 3.0};
    ref.speed_limit = 1.5;
    cpu->set_reference(ref);
    gpu->set_reference(ref);
    float x0[12] = {0, 0, 2.0f, 0, 0, 0.1f, 0.5f, 0, 0, 0, 0, 0};
    const std::vector<double> sigma = mppi_cuda_test::paper_sigma();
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
      double du = 0;
      const float* nc = cpu->nominal_controls();
      const float* ng = gpu->nominal_controls();
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < 4; ++j) du = std::max(du, std::abs(double(nc[t * 4 + j]) - ng[t * 4 + j]) / sigma[j]);
      std::printf("[ par quad ] %s step %d: |dS|/S %.3g (median %.3g), |du|/sigma %.3g\n", v.tag, step, worst_s,
                  rel[K / 2], du);
      EXPECT_LT(rel[K / 2], 1e-4) << v.tag << " step " << step;
      EXPECT_LT(worst_s, 1e-3) << v.tag << " step " << step;
      EXPECT_LT(du, 1e-3) << v.tag << " step " << step;
      cpu->shift();
      gpu->shift();
      x0[0] += 0.01f;
    }
  }
}

// A CUDA optimizer with a parameterisation replays its graph: the graphed
// and the ungraphed (controller.cuda_graph false) paths give the same floats.
TEST(ParameterizationCuda, GraphReplayMatchesUngraphedPath) {
  REQUIRE_DEVICE();
  const int K = 1000, T = 40;
  for (const Variant& v : variants(2)) {
    Pipeline pa = double_integrator(K, T), pb = double_integrator(K, T);
    PipelinePlugins a = pa.plugins(), b = pb.plugins();
    a.parameterization = make_par(v, T, 2, 0.02f);
    b.parameterization = make_par(v, T, 2, 0.02f);
    ControllerSettings s = settings(BackendChoice::kCuda, K, T, 2, TailInit::kNominal);
    std::string err;
    auto ga = Optimizer::create(s, a, &err);
    ASSERT_TRUE(ga) << err;
    s.cuda_graph = false;
    auto gb = Optimizer::create(s, b, &err);
    ASSERT_TRUE(gb) << err;
    Reference ref;
    ref.goal.position = {1.0, 1.0, 0.0};
    ga->set_reference(ref);
    gb->set_reference(ref);
    float x0[4] = {0, 0, 0, 0};
    for (int cycle = 0; cycle < 3; ++cycle) {
      ga->iterate(x0);
      gb->iterate(x0);
      const float* ua = ga->nominal_controls();
      const float* ub = gb->nominal_controls();
      for (int i = 0; i < T * 2; ++i) ASSERT_EQ(ua[i], ub[i]) << v.tag << " cycle " << cycle << " element " << i;
      const std::vector<double> sa = ga->costs(), sb = gb->costs();
      for (int k = 0; k < K; ++k) ASSERT_EQ(sa[k], sb[k]) << v.tag << " cycle " << cycle << " rollout " << k;
      ga->shift();
      gb->shift();
      x0[0] += 0.02f;
    }
  }
}

}  // namespace
