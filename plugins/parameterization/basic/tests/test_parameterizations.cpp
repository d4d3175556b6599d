// The control parameterisations: their maps, shifts and fits, their bad
// input, and the optimizer sampling theta through them (direct bit for bit,
// smooth and spline closing the loop on a double integrator).
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gaussian_sampler.hpp"
#include "mppi/optimizer.hpp"
#include "parameterizations.hpp"
#include "quadratic_goal.hpp"
#include "toy_dynamics.hpp"

using namespace mppi;
using namespace mppi::plugins;

namespace {

// One lane: theta (P x nu) -> u (T x nu).
std::vector<float> map1(const Parameterization& p, const std::vector<float>& theta, int T, int nu,
                        const float* anchor) {
  std::vector<float> u(static_cast<std::size_t>(T) * nu, 0.f);
  p.to_controls(BatchView<const float>{theta.data(), p.steps(), nu, 1, 1}, anchor,
                BatchView<float>{u.data(), T, nu, 1, 1});
  return u;
}

TEST(Parameterization, DirectIsTheIdentity) {
  DirectParameterization d;
  std::string err;
  ASSERT_TRUE(d.bind(5, 2, 0.1f, &err)) << err;
  EXPECT_TRUE(d.identity());
  EXPECT_EQ(d.steps(), 5);
  std::vector<float> th = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const float anchor[2] = {0, 0};
  EXPECT_EQ(map1(d, th, 5, 2, anchor), th);
  const float tail[2] = {-1, -2};
  d.shift(th.data(), tail);
  EXPECT_EQ(th, (std::vector<float>{3, 4, 5, 6, 7, 8, 9, 10, -1, -2}));
}

TEST(Parameterization, SmoothIntegratesTheRateFromTheAnchor) {
  SmoothParameterization s;
  s.configure({2.0, 0.5});
  std::string err;
  const int T = 6, nu = 2;
  const float dt = 0.1f;
  ASSERT_TRUE(s.bind(T, nu, dt, &err)) << err;
  EXPECT_FALSE(s.identity());
  std::vector<float> th(T * nu);
  for (int i = 0; i < T * nu; ++i) th[i] = static_cast<float>(i % 5) - 2.f;
  const float anchor[2] = {1.0f, -0.5f};
  const std::vector<float> u = map1(s, th, T, nu, anchor);
  for (int j = 0; j < nu; ++j) {
    float prev = anchor[j];
    for (int t = 0; t < T; ++t) {
      EXPECT_NEAR(u[t * nu + j], prev + dt * th[t * nu + j], 1e-6);
      prev = u[t * nu + j];
    }
  }
  // from_controls inverts it.
  std::vector<float> back(T * nu);
  s.from_controls(u.data(), anchor, back.data());
  for (int i = 0; i < T * nu; ++i) EXPECT_NEAR(back[i], th[i], 1e-4);
  // The action-smoothness cost: sum_j w_j (u_t - u_{t-1})^2 per step, from the anchor.
  std::vector<double> step(T, 0.0);
  s.control_cost(BatchView<const float>{u.data(), T, nu, 1, 1}, anchor, step.data());
  for (int t = 0; t < T; ++t) {
    double want = 0;
    for (int j = 0; j < nu; ++j) {
      const double d = static_cast<double>(u[t * nu + j]) - (t == 0 ? anchor[j] : u[(t - 1) * nu + j]);
      want += (j == 0 ? 2.0 : 0.5) * d * d;
    }
    EXPECT_NEAR(step[t], want, 1e-9) << t;
  }
  // Shift: with u_0 executed as the new anchor, the same controls one step on, the last held.
  std::vector<float> sh = th;
  const float tail[2] = {9, 9};
  s.shift(sh.data(), tail);
  const std::vector<float> u2 = map1(s, sh, T, nu, &u[0]);
  for (int t = 0; t + 1 < T; ++t)
    for (int j = 0; j < nu; ++j) EXPECT_NEAR(u2[t * nu + j], u[(t + 1) * nu + j], 1e-5);
  for (int j = 0; j < nu; ++j) EXPECT_NEAR(u2[(T - 1) * nu + j], u[(T - 1) * nu + j], 1e-5);
}

TEST(Parameterization, SplineInterpolatesItsKnots) {
  const int T = 13, nu = 1, P = 4;  // knots at steps 0, 4, 8, 12
  const std::vector<float> knots = {0.f, 2.f, -1.f, 3.f};
  const float anchor[1] = {0};
  for (const char* mode : {"linear", "cubic"}) {
    SplineParameterization sp;
    sp.configure(P, mode);
    std::string err;
    ASSERT_TRUE(sp.bind(T, nu, 0.05f, &err)) << err;
    EXPECT_EQ(sp.steps(), P);
    const std::vector<float> u = map1(sp, knots, T, nu, anchor);
    for (int i = 0; i < P; ++i) EXPECT_NEAR(u[4 * i], knots[i], 1e-6) << mode << " knot " << i;
    if (std::string(mode) == "linear") {
      EXPECT_NEAR(u[2], 1.0f, 1e-6);
      EXPECT_NEAR(u[6], 0.5f, 1e-6);
      EXPECT_NEAR(u[11], 2.0f, 1e-6);
    } else {
      EXPECT_NE(u[2], 1.0f);  // curved between the knots
    }
    // A straight line is reproduced exactly by both, ends included.
    const std::vector<float> line = {1.f, 3.f, 5.f, 7.f};
    const std::vector<float> ul = map1(sp, line, T, nu, anchor);
    for (int t = 0; t < T; ++t) EXPECT_NEAR(ul[t], 1.f + 0.5f * t, 1e-5) << mode << " t " << t;
    // Shift: knot i takes the curve's value one step later; the last the tail.
    std::vector<float> sh = line;
    const float tail[1] = {-4};
    sp.shift(sh.data(), tail);
    EXPECT_NEAR(sh[0], 1.5f, 1e-5);
    EXPECT_NEAR(sh[2], 5.5f, 1e-5);
    EXPECT_EQ(sh[3], -4.f);
    // from_controls samples u at the knot steps.
    std::vector<float> fit(P);
    sp.from_controls(ul.data(), anchor, fit.data());
    for (int i = 0; i < P; ++i) EXPECT_NEAR(fit[i], line[i], 1e-5);
  }
}

TEST(Parameterization, BadSizesAreOneLineErrors) {
  std::string err;
  SplineParameterization sp;
  sp.configure(30, "linear");
  EXPECT_FALSE(sp.bind(20, 2, 0.05f, &err));
  EXPECT_EQ(err, "knots 30 is outside 2..horizon (20 steps); use at most one knot per step");
  sp.configure(1, "linear");
  EXPECT_FALSE(sp.bind(20, 2, 0.05f, &err));
  sp.configure(4, "quadratic");
  EXPECT_FALSE(sp.bind(20, 2, 0.05f, &err));
  EXPECT_NE(err.find("linear, cubic"), std::string::npos);
  SmoothParameterization sm;
  sm.configure({1.0, 2.0, 3.0});
  EXPECT_FALSE(sm.bind(20, 2, 0.05f, &err));
  EXPECT_EQ(err, "smoothness has 3 values but the dynamics has 2 controls; give 1 value (every channel) or 2");
  EXPECT_EQ(err.find('\n'), std::string::npos);
  // The declared ranges (checked at the YAML position by the loader).
  SplineParameterization decl;
  ParameterDeclarer p;
  decl.declare_parameters(p);
  const ParamSpec* knots = p.find("knots");
  ASSERT_NE(knots, nullptr);
  EXPECT_FALSE(knots->IsValid(ParamValue(std::int64_t(1)), &err));
  EXPECT_TRUE(knots->IsValid(ParamValue(std::int64_t(2)), &err));
}

// ---- the optimizer ------------------------------------------------------------------------

PipelinePlugins di_pipeline(std::shared_ptr<Parameterization> par, double sigma = 1.0) {
  PipelinePlugins p;
  auto d = std::make_shared<DoubleIntegrator>();
  d->configure(2, 5.0);
  p.dynamics = d;
  auto s = std::make_shared<GaussianSampler>();
  s->configure_diagonal({sigma, sigma});
  p.sampler = s;
  auto c = std::make_shared<QuadraticGoalCost>();
  c->configure({1, 1, 0.1, 0.1}, {1, 2, 0, 0}, 10.0, 0);
  p.costs.push_back({c, 1.0});
  p.parameterization = std::move(par);
  return p;
}

ControllerSettings settings(int K = 128, int T = 30) {
  ControllerSettings s;
  s.rollouts = K;
  s.horizon = T;
  s.dt = 0.05;
  s.lambda = 1.0;
  s.nu = 10.0;
  s.threads = 2;
  s.seed = 3;
  s.tail_init = TailInit::kZero;
  return s;
}

// Closed loop on the model itself: returns the final state and the mean |du| of the sent commands.
struct Flight {
  float x[4];
  double mean_du;
  double mean_dist;  // mean distance to the goal (1, 2) over the second half of the flight
};
Flight fly(Optimizer& opt, int cycles) {
  DoubleIntegrator model;
  model.configure(2, 5.0);
  Flight f{{0, 0, 0, 0}, 0.0, 0.0};
  float prev[2] = {0, 0};
  for (int c = 0; c < cycles; ++c) {
    const float* u = opt.iterate(f.x);
    f.mean_du += (std::abs(u[0] - prev[0]) + std::abs(u[1] - prev[1])) / cycles;
    prev[0] = u[0];
    prev[1] = u[1];
    float xn[4];
    model.step(BatchView<const float>{f.x, 1, 4, 1, 1}, BatchView<const float>{u, 1, 2, 1, 1}, 0.05f,
               BatchView<float>{xn, 1, 4, 1, 1});
    std::copy(xn, xn + 4, f.x);
    if (2 * c >= cycles) f.mean_dist += std::hypot(f.x[0] - 1.0, f.x[1] - 2.0) / (cycles - cycles / 2);
    opt.shift();
  }
  return f;
}

TEST(Parameterization, DirectGivesTheOptimizersOwnResultsBitForBit) {
  std::string err;
  auto plain = Optimizer::create(settings(), di_pipeline(nullptr), &err);
  ASSERT_TRUE(plain) << err;
  auto direct = Optimizer::create(settings(), di_pipeline(std::make_shared<DirectParameterization>()), &err);
  ASSERT_TRUE(direct) << err;
  const Flight a = fly(*plain, 20), b = fly(*direct, 20);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a.x[i], b.x[i]);
  for (int i = 0; i < 30 * 2; ++i) EXPECT_EQ(plain->nominal_controls()[i], direct->nominal_controls()[i]);
}

TEST(Parameterization, SmoothAndSplineReachTheGoal) {
  std::string err;
  auto smooth = std::make_shared<SmoothParameterization>();
  smooth->configure({0.5});
  ASSERT_TRUE(smooth->bind(30, 2, 0.05f, &err)) << err;
  auto spline = std::make_shared<SplineParameterization>();
  spline->configure(6, "cubic");
  ASSERT_TRUE(spline->bind(30, 2, 0.05f, &err)) << err;
  auto direct = Optimizer::create(settings(), di_pipeline(nullptr), &err);
  ASSERT_TRUE(direct) << err;
  // The smooth sampler's sigma is a rate [u/s]: sigma 5 moves u by about 0.25 per step of 0.05 s.
  auto os = Optimizer::create(settings(), di_pipeline(smooth, 5.0), &err);
  ASSERT_TRUE(os) << err;
  auto op = Optimizer::create(settings(), di_pipeline(spline), &err);
  ASSERT_TRUE(op) << err;
  const Flight fd = fly(*direct, 160), fs = fly(*os, 160), fp = fly(*op, 160);
  for (const Flight* f : {&fd, &fs, &fp}) {
    std::printf("[ flight   ] final x %.3f %.3f, mean distance to the goal %.3f (from 2.236)\n", f->x[0],
                f->x[1], f->mean_dist);
  }
  EXPECT_LT(fs.mean_dist, 0.6);
  EXPECT_LT(fp.mean_dist, 0.3);
  // Less chatter in the sent commands than sampling u directly.
  EXPECT_LT(fs.mean_du, 0.5 * fd.mean_du) << fs.mean_du << " vs " << fd.mean_du;
  EXPECT_LT(fp.mean_du, 0.5 * fd.mean_du) << fp.mean_du << " vs " << fd.mean_du;
  std::printf("[ du       ] mean |du| per cycle: direct %.4f, smooth %.4f, spline %.4f\n", fd.mean_du, fs.mean_du,
              fp.mean_du);
}

TEST(Parameterization, SplineNominalSequenceIsPiecewiseLinear) {
  std::string err;
  auto spline = std::make_shared<SplineParameterization>();
  spline->configure(4, "linear");  // T 31: knots at steps 0, 10, 20, 30
  auto opt = Optimizer::create(settings(96, 31), di_pipeline(spline), &err);
  ASSERT_TRUE(opt) << err;
  const float x0[4] = {0, 0, 0, 0};
  opt->iterate(x0);
  const float* u = opt->nominal_controls();
  for (int t = 1; t < 30; ++t) {
    if (t % 10 == 0) continue;  // a knot
    for (int j = 0; j < 2; ++j) {
      const float second = u[(t + 1) * 2 + j] - 2 * u[t * 2 + j] + u[(t - 1) * 2 + j];
      EXPECT_NEAR(second, 0.f, 1e-4) << "t " << t;
    }
  }
}

TEST(Parameterization, SameResultForAnyThreadCount) {
  std::string err;
  std::vector<float> seq[2];
  for (int i = 0; i < 2; ++i) {
    auto smooth = std::make_shared<SmoothParameterization>();
    smooth->configure({0.1, 0.2});
    ControllerSettings s = settings(200, 20);
    s.threads = i == 0 ? 1 : 3;
    s.iterations = 2;
    auto opt = Optimizer::create(s, di_pipeline(smooth, 10.0), &err);
    ASSERT_TRUE(opt) << err;
    fly(*opt, 5);
    seq[i].assign(opt->nominal_controls(), opt->nominal_controls() + 40);
  }
  EXPECT_EQ(seq[0], seq[1]);
}

TEST(Parameterization, OptimizerRefusesWhatItCannotServe) {
  std::string err;
  auto spline = std::make_shared<SplineParameterization>();
  spline->configure(40, "linear");
  EXPECT_FALSE(Optimizer::create(settings(64, 30), di_pipeline(spline), &err));
  EXPECT_EQ(err, "parameterization: knots 40 is outside 2..horizon (30 steps); use at most one knot per step");
  auto smooth = std::make_shared<SmoothParameterization>();
  smooth->configure({1, 1, 1});
  EXPECT_FALSE(Optimizer::create(settings(64, 30), di_pipeline(smooth), &err));
  EXPECT_NE(err.find("smoothness has 3 values but the dynamics has 2 controls"), std::string::npos) << err;
  smooth->configure({1});
  ControllerSettings s = settings(64, 30);
  s.weighting = Weighting::kCostToGo;
  EXPECT_FALSE(Optimizer::create(s, di_pipeline(smooth), &err));
  EXPECT_NE(err.find("'cost_to_go' needs the direct parameterization"), std::string::npos) << err;
  // backend cuda: served where there is a device (the parity tests in
  // tests/cuda compare it with the CPU); refused with one line elsewhere,
  // never for want of a device half.
  s = settings(64, 30);
  s.backend = BackendChoice::kCuda;
  err.clear();
  auto on_cuda = Optimizer::create(s, di_pipeline(smooth), &err);
  if (on_cuda) {
    EXPECT_EQ(on_cuda->backend(), Backend::kCuda);
  } else {
    EXPECT_TRUE(err.find("no CUDA device") != std::string::npos ||
                err.find("this build has no CUDA support") != std::string::npos)
        << err;
    EXPECT_EQ(err.find("no CUDA implementation"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
  }
}

}  // namespace
