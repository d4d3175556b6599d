// iterate() and shift() must not allocate with a parameterisation and the
// adaptive temperature either: a counting global operator new.
#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS  // this file emits the binary's replacement operators
#include "common/alloc_counter.hpp"

#include <gtest/gtest.h>

#include "gaussian_sampler.hpp"
#include "mppi/optimizer.hpp"
#include "parameterizations.hpp"
#include "quadratic_goal.hpp"
#include "toy_dynamics.hpp"

using namespace mppi;
using namespace mppi::plugins;

TEST(ParameterizationAllocation, IterateAndShiftDoNotAllocate) {
  for (const std::string which : {"smooth", "linear", "cubic"}) {
    std::shared_ptr<Parameterization> par;
    if (which == "smooth") {
      auto s = std::make_shared<SmoothParameterization>();
      s->configure({0.5, 0.1});
      par = s;
    } else {
      auto s = std::make_shared<SplineParameterization>();
      s->configure(7, which);
      par = s;
    }
    auto dyn = std::make_shared<DoubleIntegrator>();
    dyn->configure(2, 4.0);
    auto smp = std::make_shared<GaussianSampler>();
    smp->configure_diagonal({1.0, 0.5});
    auto cost = std::make_shared<QuadraticGoalCost>();
    cost->configure({1, 1, 0.1, 0.1}, {1, 2, 0, 0}, 2.0, 2);
    PipelinePlugins p{dyn, smp, nullptr, {{cost, 1.0}}, nullptr, par};
    ControllerSettings s;
    s.rollouts = 200;
    s.horizon = 40;
    s.dt = 0.05;
    s.lambda = 1.0;
    s.threads = 2;
    s.iterations = 2;
    s.temperature = Temperature::kAdaptive;
    s.ess_target = 0.05;
    std::string err;
    auto opt = Optimizer::create(s, p, &err);
    ASSERT_TRUE(opt) << err;
    float x[4] = {0, 0, 0, 0};
    opt->iterate(x);  // warm
    opt->shift();
    Reference ref;
    ref.goal.position = {1, 1, 0};
    mppi_test::AllocationScope loop;
    for (int i = 0; i < 20; ++i) {
      opt->set_reference(ref);
      const float* u = opt->iterate(x);
      opt->shift();
      x[2] += u[0] * 0.05f;
    }
    EXPECT_EQ(loop.stop(), 0) << which;
    EXPECT_GE(opt->diagnostics().effective_sample_size, 0.05 * 200 * (1 - 1e-9)) << which;
  }
}
