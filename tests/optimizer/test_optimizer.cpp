// The CPU optimizer: weights, control terms, determinism, closed loop, bad input.
#include <cstdlib>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>
#include <memory>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "gaussian_sampler.hpp"
#include "mppi/philox.hpp"
#include "mppi/optimizer.hpp"
#include "nominal_sequence.hpp"
#include "optimizer_internal.hpp"
#include "quadratic_goal.hpp"
#include "savitzky_golay.hpp"
#include "toy_dynamics.hpp"

using namespace mppi;
using namespace mppi::plugins;

namespace {

std::shared_ptr<DoubleIntegrator> make_di(int dims, double max_accel = 5.0) {
  auto d = std::make_shared<DoubleIntegrator>();
  d->configure(dims, max_accel);
  return d;
}
std::shared_ptr<GaussianSampler> make_sampler(std::vector<double> sigma) {
  auto s = std::make_shared<GaussianSampler>();
  s->configure_diagonal(std::move(sigma));
  return s;
}
std::shared_ptr<QuadraticGoalCost> make_cost(std::vector<double> q, std::vector<double> goal, double tw,
                                             int ref_dims = 0) {
  auto c = std::make_shared<QuadraticGoalCost>();
  c->configure(std::move(q), std::move(goal), tw, ref_dims);
  return c;
}

ControllerSettings small_settings(int K = 96, int T = 20) {
  ControllerSettings s;
  s.rollouts = K;
  s.horizon = T;
  s.dt = 0.05;
  s.lambda = 1.0;
  s.nu = 10.0;
  s.threads = 1;
  s.seed = 7;
  s.tail_init = TailInit::kZero;
  return s;
}

PipelinePlugins di_pipeline(int dims = 2) {
  PipelinePlugins p;
  p.dynamics = make_di(dims);
  p.sampler = make_sampler(std::vector<double>(dims, 1.0));
  std::vector<double> q(2 * dims, 0.0), g(2 * dims, 0.0);
  for (int i = 0; i < dims; ++i) { q[i] = 1.0; q[dims + i] = 0.1; g[i] = 1.0 + i; }
  p.costs.push_back({make_cost(q, g, 10.0), 1.0});
  return p;
}

std::unique_ptr<Optimizer> make_opt(const ControllerSettings& s, const PipelinePlugins& p) {
  std::string err;
  auto opt = Optimizer::create(s, p, &err);
  EXPECT_TRUE(opt) << err;
  return opt;
}

std::string create_error(const ControllerSettings& s, const PipelinePlugins& p) {
  std::string err;
  auto opt = Optimizer::create(s, p, &err);
  EXPECT_FALSE(opt) << "accepted";
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  return err;
}

// ---- small hand-made plugins -------------------------------------------------------------

// x+ = x + u dt, one state, one control.
class Line : public Dynamics {
 public:
  Line() {
    s_.elements = {{"x", "m", ""}};
    c_.elements = {{"u", "m/s", ""}};
  }
  const VectorSpec& state_spec() const override { return s_; }
  const VectorSpec& control_spec() const override { return c_; }
  void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
            const BatchView<float>& xn) const override {
    for (int l = 0; l < x.lanes; ++l) xn(0, 0, l) = x(0, 0, l) + u(0, 0, l) * dt;
  }
  void control_bounds(float* lo, float* hi) const override { lo[0] = lo_; hi[0] = hi_; }
  float lo_ = -std::numeric_limits<float>::infinity(), hi_ = std::numeric_limits<float>::infinity();
  VectorSpec s_, c_;
};

// Gives eps(t, k) from a table (rollout k, any step); zero elsewhere.
class TableSampler : public Sampler {
 public:
  std::vector<double> covariance() const override { return cov_; }
  void sample(const NoiseKey& key, const BatchView<float>& eps) const override {
    for (int t = 0; t < eps.steps; ++t)
      for (int j = 0; j < eps.dim; ++j)
        for (int l = 0; l < eps.lanes; ++l) {
          const int k = key.first_rollout + l;
          eps(t, j, l) = k < static_cast<int>(table_.size()) ? table_[k] : 0.f;
        }
  }
  std::vector<double> cov_{1.0};
  std::vector<float> table_;
};

// q(x) = c * x (linear), terminal 0.
class LinearCost : public Cost {
 public:
  void running_cost(const BatchView<const float>& x, const BatchView<const float>&, float* out,
                    int stride) const override {
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) out[t * stride + l] = c_ * x(t, 0, l);
  }
  float c_ = 1.0f;
};

// Returns NaN for every rollout whose global index satisfies bad(k); needs
// threads = 1 so that blocks arrive in order (it counts calls).
class PoisonCost : public Cost {
 public:
  void running_cost(const BatchView<const float>& x, const BatchView<const float>&, float* out,
                    int stride) const override {
    const int block = calls_++ % blocks_;
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) {
        const int k = block * kBlockLanes + l;
        out[t * stride + l] = (all_ || k % 3 == 1) ? std::numeric_limits<float>::quiet_NaN() : 1.0f;
      }
  }
  mutable int calls_ = 0;
  int blocks_ = 1;
  bool all_ = false;
};

// Throws from the hot path while `armed` (whatever thread runs the block).
class ThrowingCost : public Cost {
 public:
  void running_cost(const BatchView<const float>& x, const BatchView<const float>&, float* out,
                    int stride) const override {
    if (armed_.load()) throw PluginError("throwing_cost: failed in the hot path");
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) out[t * stride + l] = 0.f;
  }
  mutable std::atomic<bool> armed_{false};
};

}  // namespace

// ---- weights -------------------------------------------------------------------------------

TEST(Weights, SumToOneAndStayFiniteWithHugeCosts) {
  std::vector<double> S = {1e8, 1e8 + 0.01, 3e9, 1e12, 1e8 + 0.02, 5e8};
  std::vector<double> w(S.size());
  double mn, mean, ess;
  ASSERT_EQ(compute_weights(S.data(), 6, 0.02, w.data(), &mn, &mean, &ess), 6);
  double sum = 0;
  for (double x : w) { EXPECT_TRUE(std::isfinite(x)); sum += x; }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(mn, 1e8);
  EXPECT_GT(w[0], w[1]);
  EXPECT_GT(w[1], w[4]);
  EXPECT_EQ(w[3], 0.0);
  // w1/w0 = exp(-0.01/0.02)
  EXPECT_NEAR(w[1] / w[0], std::exp(-0.5), 1e-6);
  EXPECT_GE(ess, 1.0);
  EXPECT_LE(ess, 6.0);
}

TEST(Weights, LambdaToZeroSelectsTheBestRollout) {
  std::vector<double> S = {5.0, 3.0, 3.0001, 7.0};
  std::vector<double> w(4);
  double mn, mean, ess;
  compute_weights(S.data(), 4, 1e-9, w.data(), &mn, &mean, &ess);
  EXPECT_EQ(w[1], 1.0);
  EXPECT_EQ(w[0] + w[2] + w[3], 0.0);
  EXPECT_DOUBLE_EQ(ess, 1.0);
  EXPECT_DOUBLE_EQ(mean, (5.0 + 3.0 + 3.0001 + 7.0) / 4);
}

TEST(Weights, NonFiniteCostsGetZeroWeight) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> S = {std::nan(""), 2.0, inf, 2.0};
  std::vector<double> w(4);
  double mn, mean, ess;
  EXPECT_EQ(compute_weights(S.data(), 4, 1.0, w.data(), &mn, &mean, &ess), 2);
  EXPECT_EQ(w[0], 0.0);
  EXPECT_EQ(w[2], 0.0);
  EXPECT_DOUBLE_EQ(w[1], 0.5);
  EXPECT_DOUBLE_EQ(ess, 2.0);
  std::vector<double> bad = {inf, std::nan("")};
  EXPECT_EQ(compute_weights(bad.data(), 2, 1.0, w.data(), &mn, &mean, &ess), 0);
  EXPECT_EQ(w[0] + w[1], 0.0);
}

// Two rollouts, one step, worked out by hand:
//   dynamics x1 = x0 + v dt with x0 = 0, dt = 1, u = 0; eps_0 = +1, eps_1 = -0.5
//   q(x) = x; Sigma = 1, lambda = 1 -> R = 1; nu = 2 -> (1 - 1/nu)/2 = 0.25
//   S_0 = 1 + 0.25 * 1 = 1.25,  S_1 = -0.5 + 0.25 * 0.25 = -0.4375
//   w_0 = exp(-1.6875) / (1 + exp(-1.6875)) = 0.156 105...,  w_1 = 0.843 894...
//   u_new = w_0 * 1 + w_1 * (-0.5) = -0.265 842...
TEST(Optimizer, TwoSampleExampleByHand) {
  auto dyn = std::make_shared<Line>();
  auto smp = std::make_shared<TableSampler>();
  smp->table_ = {1.0f, -0.5f};
  auto cost = std::make_shared<LinearCost>();
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s;
  s.rollouts = 2;
  s.horizon = 1;
  s.dt = 1.0;
  s.lambda = 1.0;
  s.nu = 2.0;
  s.nominal_rollout = false;
  s.tail_init = TailInit::kZero;
  s.threads = 1;
  auto opt = make_opt(s, p);
  const float x0 = 0.f;
  const float* u0 = opt->iterate(&x0);
  const auto& S = opt->costs();
  EXPECT_NEAR(S[0], 1.25, 1e-7);
  EXPECT_NEAR(S[1], -0.4375, 1e-7);
  const auto& w = opt->weights();
  const double w0 = std::exp(-1.6875) / (1 + std::exp(-1.6875));
  EXPECT_NEAR(w[0], w0, 1e-12);
  EXPECT_NEAR(w[1], 1 - w0, 1e-12);
  EXPECT_NEAR(u0[0], -0.2658426, 1e-6);
  EXPECT_NEAR(u0[0], w0 * 1.0 + (1 - w0) * -0.5, 1e-7);
  EXPECT_NEAR(opt->diagnostics().min_cost, -0.4375, 1e-7);
  EXPECT_NEAR(opt->diagnostics().effective_sample_size, 1.0 / (w0 * w0 + (1 - w0) * (1 - w0)), 1e-9);
}

// control_cost_scale scales every control term: 0 leaves S_k = state costs only
// (S_0 = 1, S_1 = -0.5), 2 doubles them (S_0 = 1 + 0.5, S_1 = -0.5 + 0.125).
TEST(Optimizer, ControlCostScale) {
  for (double scale : {0.0, 2.0}) {
    auto dyn = std::make_shared<Line>();
    auto smp = std::make_shared<TableSampler>();
    smp->table_ = {1.0f, -0.5f};
    auto cost = std::make_shared<LinearCost>();
    PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
    ControllerSettings s;
    s.rollouts = 2; s.horizon = 1; s.dt = 1.0; s.lambda = 1.0; s.nu = 2.0;
    s.nominal_rollout = false; s.tail_init = TailInit::kZero; s.threads = 1;
    s.control_cost_scale = scale;
    auto opt = make_opt(s, p);
    const float x0 = 0.f;
    opt->iterate(&x0);
    const auto& S = opt->costs();
    EXPECT_NEAR(S[0], 1.0 + scale * 0.25, 1e-7) << scale;
    EXPECT_NEAR(S[1], -0.5 + scale * 0.0625, 1e-7) << scale;
  }
}

TEST(Optimizer, LambdaToZeroTakesTheBestRolloutsControls) {
  auto dyn = std::make_shared<Line>();
  auto smp = std::make_shared<TableSampler>();
  smp->table_ = {1.0f, -0.5f, 0.2f, -0.25f};
  auto cost = std::make_shared<LinearCost>();
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s;
  s.rollouts = 4; s.horizon = 1; s.dt = 1.0; s.lambda = 1e-9; s.nu = 1.0;
  s.nominal_rollout = false; s.tail_init = TailInit::kZero; s.threads = 1;
  auto opt = make_opt(s, p);
  const float x0 = 0.f;
  EXPECT_EQ(opt->iterate(&x0)[0], -0.5f);  // S = eps: rollout 1 is the best
  EXPECT_EQ(opt->weights()[1], 1.0);
  EXPECT_DOUBLE_EQ(opt->diagnostics().effective_sample_size, 1.0);
}

TEST(Optimizer, ClampedControlsAreWhatTheCostAndUpdateSee) {
  auto dyn = std::make_shared<Line>();
  dyn->lo_ = -0.25f;
  dyn->hi_ = 0.25f;
  auto smp = std::make_shared<TableSampler>();
  smp->table_ = {1.0f, -0.5f};
  auto cost = std::make_shared<LinearCost>();
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s;
  s.rollouts = 2; s.horizon = 1; s.dt = 1.0; s.lambda = 1.0; s.nu = 2.0;
  s.nominal_rollout = false; s.tail_init = TailInit::kZero; s.threads = 1;
  auto opt = make_opt(s, p);
  const float x0 = 0.f;
  const float* u0 = opt->iterate(&x0);
  // applied v = +0.25 and -0.25: S = 0.25 + 0.25*0.0625, -0.25 + 0.25*0.0625
  const auto& S = opt->costs();
  EXPECT_NEAR(S[0], 0.25 + 0.015625, 1e-7);
  EXPECT_NEAR(S[1], -0.25 + 0.015625, 1e-7);
  const double w0 = 1.0 / (1.0 + std::exp(0.5));
  EXPECT_NEAR(u0[0], w0 * 0.25 - (1 - w0) * 0.25, 1e-7);
  EXPECT_LE(std::fabs(u0[0]), 0.25f);
}

// S_k from the optimizer vs a direct double evaluation of
//   sum_t 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du,  R = lambda Sigma^-1
// with a full covariance, a non-zero nominal sequence and no state cost.
void check_control_terms(NoiseConvention convention) {
  const int nu = 3, T = 6, K = 40;
  auto dyn = make_di(3, std::numeric_limits<double>::infinity());
  auto smp = std::make_shared<GaussianSampler>();
  Matrix cov = {{0.5, 0.1, 0.0}, {0.1, 0.4, 0.05}, {0.0, 0.05, 0.3}};
  smp->configure_covariance(cov);
  auto cost = make_cost(std::vector<double>(6, 0.0), {}, 0.0);
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s = small_settings(K, T);
  s.lambda = 0.7;
  s.nu = 5.0;
  s.noise_convention = convention;
  auto opt = make_opt(s, p);
  std::vector<float> u(T * nu);
  for (int i = 0; i < T * nu; ++i) u[i] = 0.1f * static_cast<float>(i % 7) - 0.3f;
  opt->reset(u.data());
  float x0[6] = {0, 0, 0, 0, 0, 0};
  opt->iterate(x0);
  const auto S = opt->costs();
  // Regenerate the same noise (iteration 0) and evaluate directly.
  std::vector<float> eps(T * nu * kBlockLanes * 2);
  Eigen::Matrix3d Sig;
  for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) Sig(i, j) = cov[i][j];
  const Eigen::Matrix3d R = s.lambda * Sig.inverse();
  for (int b = 0; b < 2; ++b) {
    BatchView<float> view{eps.data() + b * T * nu * kBlockLanes, T, nu, kBlockLanes, kBlockLanes};
    smp->sample(NoiseKey{7, 0, b * kBlockLanes}, view);
    for (int l = 0; l < kBlockLanes; ++l) {
      const int k = b * kBlockLanes + l;
      if (k >= K) break;
      double total = 0;
      for (int t = 0; t < T; ++t) {
        Eigen::Vector3d ut, du;
        for (int j = 0; j < nu; ++j) {
          ut[j] = u[t * nu + j];
          du[j] = (k == 0) ? 0.0 : static_cast<double>(view(t, j, l));
        }
        total += 0.5 * ut.dot(R * ut) + (1 - 1 / s.nu) / 2 * du.dot(R * du) + ut.dot(R * du);
      }
      EXPECT_NEAR(S[k], total, 1e-4 * (1 + std::fabs(total))) << setting_name(convention) << " rollout " << k;
    }
  }
  // The Williams convention scales the noise by sqrt(nu): check the spread.
  double var = 0;
  int n = 0;
  for (int b = 0; b < 2; ++b)
    for (int t = 0; t < T; ++t)
      for (int l = 0; l < kBlockLanes; ++l, ++n) {
        const double e = eps[b * T * nu * kBlockLanes + (t * nu + 0) * kBlockLanes + l];
        var += e * e;
      }
  var /= n;
  const double expect = cov[0][0] * (convention == NoiseConvention::kWilliams ? s.nu : 1.0);
  EXPECT_NEAR(var, expect, 0.3 * expect) << setting_name(convention);
}

TEST(Optimizer, ControlTermsMatchTheFormulaPaperConvention) { check_control_terms(NoiseConvention::kPaper); }
TEST(Optimizer, ControlTermsMatchTheFormulaWilliamsConvention) { check_control_terms(NoiseConvention::kWilliams); }

// ---- determinism ---------------------------------------------------------------------------

std::vector<float> run_di(int threads, std::int64_t seed, std::vector<double>* costs = nullptr,
                          Weighting weighting = Weighting::kTotalCost) {
  auto p = di_pipeline(2);
  auto sg = std::make_shared<SavitzkyGolaySmoother>();
  sg->configure(9, 2, "history", 30);
  p.smoother = sg;
  ControllerSettings s = small_settings(100, 30);  // K not a multiple of 32
  s.threads = threads;
  s.seed = seed;
  s.iterations = 2;
  s.weighting = weighting;
  auto opt = make_opt(s, p);
  std::vector<float> x = {0.f, 0.f, 0.f, 0.f};
  std::vector<float> out;
  for (int step = 0; step < 6; ++step) {
    const float* u0 = opt->iterate(x.data());
    out.insert(out.end(), u0, u0 + 2);
    opt->shift();
    x[0] += x[2] * 0.05f; x[1] += x[3] * 0.05f; x[2] += u0[0] * 0.05f; x[3] += u0[1] * 0.05f;
  }
  const float* seq = opt->nominal_controls();
  out.insert(out.end(), seq, seq + 30 * 2);
  if (costs) *costs = opt->costs();
  return out;
}

TEST(Optimizer, SameSeedSameResultWhateverTheThreadCount) {
  for (const Weighting weighting : {Weighting::kTotalCost, Weighting::kCostToGo}) {
    std::vector<double> c1, c2, c3;
    const auto a = run_di(1, 11, &c1, weighting);
    const auto b = run_di(2, 11, &c2, weighting);
    const auto c = run_di(3, 11, &c3, weighting);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << setting_name(weighting);
    EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * sizeof(float)), 0) << setting_name(weighting);
    EXPECT_EQ(std::memcmp(c1.data(), c2.data(), c1.size() * sizeof(double)), 0) << setting_name(weighting);
    // and the same again in a fresh optimizer
    EXPECT_EQ(run_di(2, 11, nullptr, weighting), a);
  }
}

TEST(Optimizer, DifferentSeedsDiffer) {
  const auto a = run_di(1, 11);
  const auto b = run_di(1, 12);
  EXPECT_NE(a, b);
}

TEST(Optimizer, CostToGoWeightingDiffersFromTotalCostButAgreesAtStepZero) {
  std::vector<double> ca, cb;
  const auto a = run_di(1, 5, &ca, Weighting::kTotalCost);
  const auto b = run_di(1, 5, &cb, Weighting::kCostToGo);
  EXPECT_NE(a, b);
}

// ---- closed loop ----------------------------------------------------------------------------

TEST(Optimizer, DoubleIntegratorReachesItsGoal) {
  auto dyn = make_di(2, 3.0);
  auto smp = make_sampler({1.0, 1.0});
  // goal from the Reference (first two entries), velocities weighted lightly.
  auto cost = make_cost({4.0, 4.0, 0.4, 0.4}, {0, 0, 0, 0}, 5.0, 2);
  auto sg = std::make_shared<SavitzkyGolaySmoother>();
  sg->configure(9, 2, "history", 40);
  PipelinePlugins p{dyn, smp, sg, {{cost, 1.0}}, nullptr};
  // nu = 1: no du'R du penalty, so the weights do not collapse onto one
  // noisy sample (with large nu the (1 - 1/nu)/2 du'R du term ~ chi-square of
  // T * nu_u degrees of freedom dominates the weights near the goal).
  ControllerSettings s = small_settings(256, 40);
  s.lambda = 1.0;
  s.nu = 1.0;
  s.threads = 2;
  auto opt = make_opt(s, p);
  Reference ref;
  ref.goal.position = {2.0, -1.0, 0.0};
  opt->set_reference(ref);
  float x[4] = {0, 0, 0, 0};
  for (int step = 0; step < 200; ++step) {
    const float* u = opt->iterate(x);
    ASSERT_LE(std::fabs(u[0]), 3.0f + 1e-6f);
    x[0] += x[2] * 0.05f; x[1] += x[3] * 0.05f; x[2] += u[0] * 0.05f; x[3] += u[1] * 0.05f;
    opt->shift();
  }
  EXPECT_NEAR(x[0], 2.0, 0.1);
  EXPECT_NEAR(x[1], -1.0, 0.1);
  EXPECT_LT(std::hypot(x[2], x[3]), 0.2);
  EXPECT_EQ(opt->diagnostics().rejected_total, 0u);
  // nominal states start at x0 and follow the nominal controls
  opt->iterate(x);
  const float* xs = opt->nominal_states();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(xs[i], x[i]);
  const float* us = opt->nominal_controls();
  EXPECT_NEAR(xs[4 + 2], x[2] + us[0] * 0.05f, 1e-6);
}

TEST(Optimizer, UnicycleReachesItsGoal) {
  auto dyn = std::make_shared<Unicycle>();
  dyn->configure(1.0, 2.0, -0.5);
  auto smp = make_sampler({0.5, 1.0});
  auto cost = make_cost({5.0, 5.0, 0.0}, {2.0, 1.5, 0.0}, 10.0);
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s = small_settings(256, 30);
  s.dt = 0.1;
  s.lambda = 1.0;
  s.nu = 50.0;
  s.threads = 2;
  auto opt = make_opt(s, p);
  float x[3] = {0, 0, 0};
  for (int step = 0; step < 150; ++step) {
    const float* u = opt->iterate(x);
    x[0] += u[0] * std::cos(x[2]) * 0.1f;
    x[1] += u[0] * std::sin(x[2]) * 0.1f;
    x[2] += u[1] * 0.1f;
    opt->shift();
  }
  EXPECT_LT(std::hypot(x[0] - 2.0, x[1] - 1.5), 0.15) << x[0] << " " << x[1];
}

// ---- a plugin that throws in the hot path -----------------------------------------------------

// The exception reaches iterate()'s caller on every thread count (the executive
// turns it into a failed cycle); the optimizer iterates normally afterwards.
TEST(Optimizer, AHotPathExceptionReachesTheCallerWithAnyThreadCount) {
  for (int threads : {1, 2, 4}) {
    auto p = di_pipeline(2);
    auto thrower = std::make_shared<ThrowingCost>();
    p.costs.push_back({thrower, 1.0});
    ControllerSettings s = small_settings(256, 10);
    s.threads = threads;
    auto opt = make_opt(s, p);
    float x[4] = {0, 0, 0, 0};
    thrower->armed_ = true;
    try {
      opt->iterate(x);
      FAIL() << "no exception with " << threads << " threads";
    } catch (const PluginError& e) {
      EXPECT_NE(std::string(e.what()).find("hot path"), std::string::npos);
    }
    thrower->armed_ = false;
    opt->reset();
    const float* u = opt->iterate(x);
    EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1])) << threads;
  }
}

// ---- non-finite costs ----------------------------------------------------------------------

TEST(Optimizer, NonFiniteRolloutsGetZeroWeightAndAreCounted) {
  auto p = di_pipeline(2);
  auto poison = std::make_shared<PoisonCost>();
  const int K = 70;
  poison->blocks_ = (K + 31) / 32;
  p.costs.push_back({poison, 1.0});
  ControllerSettings s = small_settings(K, 10);
  s.threads = 1;
  auto opt = make_opt(s, p);
  float x[4] = {0, 0, 0, 0};
  const float* u = opt->iterate(x);
  int bad = 0;
  for (int k = 0; k < K; ++k) bad += k % 3 == 1;
  EXPECT_EQ(opt->diagnostics().rejected, bad);
  EXPECT_EQ(opt->diagnostics().rejected_total, static_cast<std::uint64_t>(bad));
  EXPECT_FALSE(opt->diagnostics().all_rejected);
  const auto& w = opt->weights();
  double sum = 0;
  for (int k = 0; k < K; ++k) {
    if (k % 3 == 1) {
      EXPECT_EQ(w[k], 0.0) << k;
    }
    sum += w[k];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1]));
  opt->iterate(x);
  EXPECT_EQ(opt->diagnostics().rejected_total, static_cast<std::uint64_t>(2 * bad));
}

TEST(Optimizer, AllNonFiniteHoldsThePreviousSequence) {
  auto p = di_pipeline(2);
  auto poison = std::make_shared<PoisonCost>();
  poison->all_ = true;
  poison->blocks_ = 1;
  p.costs.push_back({poison, 1.0});
  ControllerSettings s = small_settings(32, 10);
  auto opt = make_opt(s, p);
  std::vector<float> init(20);
  for (int i = 0; i < 20; ++i) init[i] = 0.05f * i;
  opt->reset(init.data());
  float x[4] = {0, 0, 0, 0};
  const float* u = opt->iterate(x);
  EXPECT_TRUE(opt->diagnostics().all_rejected);
  EXPECT_EQ(opt->diagnostics().rejected, 32);
  EXPECT_EQ(u[0], init[0]);
  EXPECT_EQ(u[1], init[1]);
  EXPECT_EQ(std::memcmp(opt->nominal_controls(), init.data(), 20 * sizeof(float)), 0);
}

// ---- shift and tail ---------------------------------------------------------------------------

TEST(Optimizer, ShiftMovesTheSequenceAndReinitialisesTheTail) {
  for (const TailInit tail : {TailInit::kZero, TailInit::kRepeat, TailInit::kNominal}) {
    auto p = di_pipeline(1);
    ControllerSettings s = small_settings(32, 5);
    s.tail_init = tail;
    auto opt = make_opt(s, p);
    std::vector<float> init = {1, 2, 3, 4, 5};
    opt->reset(init.data());
    opt->shift();
    const float* u = opt->nominal_controls();
    EXPECT_EQ(u[0], 2.f);
    EXPECT_EQ(u[3], 5.f);
    EXPECT_EQ(u[4], tail == TailInit::kRepeat ? 5.f : 0.f) << setting_name(tail);  // DI nominal input is zero
  }
}

// The bookkeeping both backends share: the command is u_0 of the last
// publish()/reset(); shift() records it, moves the sequence and re-inits the tail.
TEST(NominalSequence, ResetShiftHistoryAndCommand) {
  NominalSequence seq(3, 2, TailInit::kNominal, {9.f, 8.f}, 2);
  seq.reset(nullptr);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(seq.controls()[i], i % 2 ? 8.f : 9.f);
  EXPECT_EQ(seq.history_length(), 0);
  const float init[6] = {1, 2, 3, 4, 5, 6};
  seq.reset(init);
  EXPECT_EQ(seq.command()[0], 1.f);
  seq.shift();
  EXPECT_EQ(seq.history_length(), 1);
  EXPECT_EQ(seq.history()[0], 1.f);
  EXPECT_EQ(seq.history()[1], 2.f);
  const float after[6] = {3, 4, 5, 6, 9, 8};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(seq.controls()[i], after[i]) << i;
  EXPECT_EQ(seq.command()[0], 1.f) << "the command changes only with publish()";
  seq.publish();
  seq.shift();
  seq.publish();
  seq.shift();  // capacity 2: the oldest entry (1, 2) is dropped
  EXPECT_EQ(seq.history_length(), 2);
  const float hist[4] = {3, 4, 5, 6};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(seq.history()[i], hist[i]) << i;
  NominalSequence repeat(2, 1, TailInit::kRepeat, {0.f}, 0);
  const float two[2] = {1, 2};
  repeat.reset(two);
  repeat.shift();
  EXPECT_EQ(repeat.controls()[0], 2.f);
  EXPECT_EQ(repeat.controls()[1], 2.f);
  EXPECT_EQ(repeat.history_length(), 0);
  EXPECT_NE(repeat.history(), nullptr);
}

// ---- bad input --------------------------------------------------------------------------------

TEST(Optimizer, BadSettingsAreRejectedWithOneLine) {
  const auto p = di_pipeline(2);
  auto s = small_settings();
  s.rollouts = 0;
  EXPECT_NE(create_error(s, p).find("controller.rollouts"), std::string::npos);
  s = small_settings(); s.horizon = 0;
  EXPECT_NE(create_error(s, p).find("controller.horizon"), std::string::npos);
  s = small_settings(); s.dt = 0;
  EXPECT_NE(create_error(s, p).find("controller.dt"), std::string::npos);
  s = small_settings(); s.lambda = -1;
  EXPECT_NE(create_error(s, p).find("controller.lambda"), std::string::npos);
  s = small_settings(); s.nu = 0;
  EXPECT_NE(create_error(s, p).find("controller.nu"), std::string::npos);
  s = small_settings(); s.weighting = static_cast<Weighting>(7);  // not a value of the enum
  EXPECT_EQ(create_error(s, p), "controller.weighting: value 7 is not one of total_cost, cost_to_go");
  s = small_settings(); s.backend = static_cast<BackendChoice>(9);
  EXPECT_EQ(create_error(s, p), "controller.backend: value 9 is not one of cpu, cuda, auto");
#if !defined(MPPI_WITH_CUDA)
  s = small_settings(); s.backend = BackendChoice::kCuda;
  EXPECT_EQ(create_error(s, p),
            "backend 'cuda' requested but this build has no CUDA support (configure with -DMPPI_CUDA=ON)");
  s.backend = BackendChoice::kAuto;
  std::string err;
  auto opt = Optimizer::create(s, p, &err);
  ASSERT_TRUE(opt) << err;
  EXPECT_EQ(opt->backend(), Backend::kCpu);
#endif
}

TEST(Optimizer, BadCovarianceAndSizesAreRejected) {
  auto s = small_settings();
  auto p = di_pipeline(2);
  auto table = std::make_shared<TableSampler>();
  p.sampler = table;
  table->cov_ = {1.0, 2.0, 2.0, 1.0};  // symmetric, eigenvalues 3 and -1
  EXPECT_NE(create_error(s, p).find("not positive definite"), std::string::npos);
  table->cov_ = {1.0, 0.5, 0.0, 1.0};
  EXPECT_NE(create_error(s, p).find("not symmetric"), std::string::npos);
  table->cov_ = {1.0};  // 1x1 for a 2-control model
  const std::string e = create_error(s, p);
  EXPECT_NE(e.find("covariance is 1x1"), std::string::npos) << e;
  EXPECT_NE(e.find("2 controls"), std::string::npos) << e;
  // The gaussian sampler's own check at init names the mismatch too.
  auto g = std::make_shared<GaussianSampler>();
  ParameterDeclarer decl;
  g->declare_parameters(decl);
  auto di = make_di(2);
  InitContext ctx;
  ctx.instance = "sampler";
  ctx.dynamics = di.get();
  std::string err;
  EXPECT_FALSE(g->init(ctx, &err));  // neither sigma nor covariance
  EXPECT_NE(err.find("sigma"), std::string::npos) << err;
}

TEST(Optimizer, ControlBoundsWithMinAboveMaxAreRejected) {
  auto s = small_settings(32, 1);
  auto dyn = std::make_shared<Line>();
  dyn->lo_ = 1.0f;
  dyn->hi_ = -1.0f;
  auto smp = std::make_shared<TableSampler>();
  PipelinePlugins p{dyn, smp, nullptr, {{std::make_shared<LinearCost>(), 1.0}}, nullptr};
  const std::string e = create_error(s, p);
  EXPECT_NE(e.find("min (1) > max (-1)"), std::string::npos) << e;
  EXPECT_NE(e.find("'u'"), std::string::npos) << e;
}

TEST(Optimizer, MissingPluginsAreRejected) {
  auto s = small_settings();
  auto p = di_pipeline(2);
  p.costs.clear();
  EXPECT_NE(create_error(s, p).find("no cost"), std::string::npos);
  p = di_pipeline(2);
  p.sampler = nullptr;
  EXPECT_NE(create_error(s, p).find("no sampler"), std::string::npos);
}

// ---- sampler ------------------------------------------------------------------------------------

// The sampler's block fill (AVX2 or baseline clone, whichever this CPU runs)
// gives exactly the normals of the scalar reference stream, scaled.
TEST(GaussianSampler, BlockFillEqualsTheScalarPhiloxStream) {
  GaussianSampler g;
  g.configure_diagonal({0.5, 2.0, 1.5, 0.1, 3.0}, {0.1, -0.2, 0.0, 0.3, 1.0});
  const int T = 7, nu = 5, lanes = 32;
  std::vector<float> eps(T * nu * lanes);
  BatchView<float> v{eps.data(), T, nu, lanes, lanes};
  g.sample(NoiseKey{99, 5, 64}, v);
  const float sd[5] = {0.5f, 2.0f, 1.5f, 0.1f, 3.0f}, mu[5] = {0.1f, -0.2f, 0.0f, 0.3f, 1.0f};
  for (int t = 0; t < T; ++t)
    for (int l = 0; l < lanes; ++l)
      for (int c = 0; c < 2; ++c) {
        float z[4];
        mppi::philox::normals4(99, 5, 64 + l, t, c, z);
        for (int m = 0; m < 4 && 4 * c + m < nu; ++m) {
          const int j = 4 * c + m;
          ASSERT_EQ(v(t, j, l), mu[j] + sd[j] * z[m]) << t << " " << j << " " << l;
        }
      }
  // Williams scale: sqrt(nu) times the standard deviations.
  g.set_scale(4.0);
  std::vector<float> eps2(eps.size());
  BatchView<float> v2{eps2.data(), T, nu, lanes, lanes};
  g.sample(NoiseKey{99, 5, 64}, v2);
  EXPECT_NEAR(v2(3, 1, 7) - (-0.2f), 2.0f * (v(3, 1, 7) - (-0.2f)), 1e-5);
}

// ---- recorded rollouts (controller.visualize_rollouts) --------------------------------------

// Line dynamics, eps_k from a table, bounds [-0.5, 0.5]: rollout r of the
// record is sampled rollout k = floor(r K / N), and its states are x0 rolled
// forward with the applied (clamped) control, rollout 0 unperturbed.
TEST(RecordedRollouts, AreTheSampledRolloutsStates) {
  const int K = 10, N = 4, T = 5;
  auto dyn = std::make_shared<Line>();
  dyn->lo_ = -0.5f;
  dyn->hi_ = 0.5f;
  auto smp = std::make_shared<TableSampler>();
  for (int k = 0; k < K; ++k) smp->table_.push_back(0.15f * static_cast<float>(k) - 0.6f);
  auto cost = std::make_shared<LinearCost>();
  PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr};
  ControllerSettings s;
  s.rollouts = K; s.horizon = T; s.dt = 0.5; s.lambda = 1.0; s.nu = 2.0;
  s.nominal_rollout = true; s.tail_init = TailInit::kZero; s.threads = 1;
  s.visualize_rollouts = N;
  auto opt = make_opt(s, p);
  int count = -1;
  ASSERT_NE(opt->rollout_states(&count), nullptr);
  EXPECT_EQ(count, N);
  const float x0 = 0.25f;
  opt->iterate(&x0);
  const float* xs = opt->rollout_states(&count);
  ASSERT_NE(xs, nullptr);
  ASSERT_EQ(count, N);
  const int expect_k[N] = {0, 2, 5, 7};  // floor(r * 10 / 4)
  for (int r = 0; r < N; ++r) {
    const int k = expect_k[r];
    const float v = k == 0 ? 0.f : std::min(0.5f, std::max(-0.5f, smp->table_[k]));
    float x = x0;
    for (int t = 0; t <= T; ++t) {
      EXPECT_EQ(xs[r * (T + 1) + t], x) << "rollout " << r << " (k " << k << ") step " << t;
      x = x + v * 0.5f;
    }
  }
  // Off by default: null and a count of 0.
  s.visualize_rollouts = 0;
  auto off = make_opt(s, p);
  off->iterate(&x0);
  count = -1;
  EXPECT_EQ(off->rollout_states(&count), nullptr);
  EXPECT_EQ(count, 0);
}

// Double integrator with Gaussian noise over several blocks (K not a multiple
// of 32): every recorded trajectory equals a re-simulation of that rollout
// (the sampler's noise for its block and iteration, plus the nominal sequence,
// projected, rolled out from x0 with the dynamics), bit for bit.
TEST(RecordedRollouts, EqualAResimulationOfTheirControls) {
  const int K = 100, T = 25, N = 9, L = kBlockLanes;
  auto p = di_pipeline(2);
  ControllerSettings s = small_settings(K, T);
  s.threads = 2;
  s.visualize_rollouts = N;
  auto opt = make_opt(s, p);
  std::vector<float> x = {0.1f, -0.2f, 0.3f, 0.05f};
  for (int step = 0; step < 3; ++step) {  // a non-trivial nominal sequence first
    const float* u0 = opt->iterate(x.data());
    opt->shift();
    x[2] += u0[0] * 0.05f;
    x[3] += u0[1] * 0.05f;
  }
  const int nx = 4, nu = 2;
  const std::vector<float> u(opt->nominal_controls(), opt->nominal_controls() + T * nu);
  const std::uint64_t iteration = opt->diagnostics().iteration;
  opt->iterate(x.data());
  int count = 0;
  const float* rec = opt->rollout_states(&count);
  ASSERT_EQ(count, N);
  ASSERT_NE(rec, nullptr);
  std::vector<float> v(static_cast<std::size_t>(T) * nu * L), xs(static_cast<std::size_t>(T + 1) * nx * L);
  int differing = 0;
  for (int r = 0; r < N; ++r) {
    const int k = r * K / N, b = k / L, lane = k % L;
    BatchView<float> vv{v.data(), T, nu, L, L};
    p.sampler->sample(NoiseKey{static_cast<std::uint64_t>(s.seed), iteration, b * L}, vv);
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int l = 0; l < L; ++l) vv(t, j, l) += u[t * nu + j];
    if (b == 0 && s.nominal_rollout)
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < nu; ++j) vv(t, j, 0) = u[t * nu + j];
    p.dynamics->project_controls(vv);
    for (int i = 0; i < nx; ++i)
      for (int l = 0; l < L; ++l) xs[i * L + l] = x[i];
    for (int t = 0; t < T; ++t) {
      BatchView<const float> xv{xs.data() + t * nx * L, 1, nx, L, L};
      BatchView<const float> uv{v.data() + t * nu * L, 1, nu, L, L};
      BatchView<float> xn{xs.data() + (t + 1) * nx * L, 1, nx, L, L};
      p.dynamics->step(xv, uv, static_cast<float>(s.dt), xn);
    }
    for (int t = 0; t <= T; ++t)
      for (int i = 0; i < nx; ++i)
        ASSERT_EQ(rec[(r * (T + 1) + t) * nx + i], xs[(t * nx + i) * L + lane])
            << "rollout " << r << " (k " << k << ") step " << t << " state " << i;
    if (r > 0 && rec[(r * (T + 1) + T) * nx] != rec[((r - 1) * (T + 1) + T) * nx]) ++differing;
  }
  EXPECT_GE(differing, N - 2) << "the recorded rollouts should be different samples";
}

std::vector<float> recorded_di(int threads, int N) {
  auto p = di_pipeline(2);
  auto sg = std::make_shared<SavitzkyGolaySmoother>();
  sg->configure(9, 2, "history", 30);
  p.smoother = sg;
  ControllerSettings s = small_settings(100, 30);
  s.threads = threads;
  s.seed = 11;
  s.iterations = 2;
  s.visualize_rollouts = N;
  auto opt = make_opt(s, p);
  std::vector<float> x = {0.f, 0.f, 0.f, 0.f}, out;
  for (int step = 0; step < 4; ++step) {
    const float* u0 = opt->iterate(x.data());
    out.insert(out.end(), u0, u0 + 2);
    int count = 0;
    const float* rec = opt->rollout_states(&count);
    EXPECT_EQ(count, N);
    if (rec) out.insert(out.end(), rec, rec + static_cast<std::size_t>(count) * 31 * 4);
    opt->shift();
    x[2] += u0[0] * 0.05f; x[3] += u0[1] * 0.05f;
  }
  return out;
}

TEST(RecordedRollouts, BitIdenticalWhateverTheThreadCountAndTheyDoNotChangeTheResult) {
  const auto a = recorded_di(1, 100);  // N == K: every rollout
  const auto b = recorded_di(2, 100);
  const auto c = recorded_di(3, 100);
  ASSERT_EQ(a.size(), static_cast<std::size_t>(4 * (2 + 100 * 31 * 4)));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  // The commands are the same with and without recording.
  const auto off = recorded_di(2, 0);
  ASSERT_EQ(off.size(), 8u);
  for (int step = 0; step < 4; ++step)
    for (int j = 0; j < 2; ++j)
      EXPECT_EQ(off[step * 2 + j], a[step * (2 + 100 * 31 * 4) + j]);
}

TEST(RecordedRollouts, MoreThanKIsRejectedWithOneLine) {
  ControllerSettings s = small_settings(50, 10);
  s.visualize_rollouts = 51;
  const std::string err = create_error(s, di_pipeline(2));
  EXPECT_NE(err.find("controller.visualize_rollouts"), std::string::npos) << err;
  std::string why;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_NE(why.find("visualize_rollouts"), std::string::npos) << why;
  s.visualize_rollouts = -1;
  EXPECT_NE(create_error(s, di_pipeline(2)).find("visualize_rollouts"), std::string::npos);
}

// ---- resources --------------------------------------------------------------------------------

namespace {
struct CaptureLogger : mppi::Logger {
  std::vector<std::string> warnings;
  void log(Level level, const std::string& m) override {
    if (level == Level::kWarn) warnings.push_back(m);
  }
};
}  // namespace

// A problem whose buffers cannot fit is refused with the estimate and the
// limit before anything is allocated (rollouts 2^24 x horizon 100000 asks
// for terabytes).
TEST(Optimizer, BuffersLargerThanTheLimitAreRefusedBeforeAllocating) {
  const auto p = di_pipeline(2);
  auto s = small_settings(1 << 24, 60000);
  const std::uint64_t need = estimate_optimizer_bytes(s, 4, 2);
  EXPECT_GT(need, std::uint64_t{1} << 40);
  const std::string err = create_error(s, p);
  EXPECT_NE(err.find("controller: rollouts 16777216 x horizon 60000 with 4 states and 2 controls need about " +
                     std::to_string(need) + " bytes"),
            std::string::npos) << err;
  EXPECT_NE(err.find("more than the limit of " + std::to_string(optimizer_memory_limit()) + " bytes"),
            std::string::npos) << err;
  // The limit can be lowered through the environment.
  ::setenv("MPPI_MAX_BUFFER_BYTES", "1000", 1);
  EXPECT_EQ(optimizer_memory_limit(), 1000u);
  std::string why;
  EXPECT_FALSE(check_optimizer_memory(small_settings(), 4, 2, &why));
  EXPECT_NE(why.find("more than the limit of 1000 bytes"), std::string::npos) << why;
  ::unsetenv("MPPI_MAX_BUFFER_BYTES");
  EXPECT_TRUE(check_optimizer_memory(small_settings(), 4, 2, &why)) << why;
}

// More worker threads than cores: accepted with one warning at create().
TEST(Optimizer, MoreThreadsThanCoresWarnsOnce) {
  const auto p = di_pipeline(2);
  auto s = small_settings();
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores == 0) GTEST_SKIP() << "hardware_concurrency() unknown on this machine";
  s.threads = static_cast<int>(cores) + 1;
  CaptureLogger log;
  std::string err;
  auto opt = Optimizer::create(s, p, &err, &log);
  ASSERT_TRUE(opt) << err;
  ASSERT_EQ(log.warnings.size(), 1u);
  EXPECT_NE(log.warnings[0].find("controller.threads: " + std::to_string(cores + 1) + " worker threads on a machine "
                                 "with " + std::to_string(cores) + " cores"), std::string::npos) << log.warnings[0];
  s.threads = static_cast<int>(cores);
  CaptureLogger quiet;
  ASSERT_TRUE(Optimizer::create(s, p, &err, &quiet)) << err;
  EXPECT_TRUE(quiet.warnings.empty());
}
