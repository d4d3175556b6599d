// iterate() and shift() must not allocate: a counting global operator new.
#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS  // this file emits the binary's replacement operators
#include "common/alloc_counter.hpp"

#include <gtest/gtest.h>

#include "gaussian_sampler.hpp"
#include "mppi/optimizer.hpp"
#include "quadratic_goal.hpp"
#include "savitzky_golay.hpp"
#include "toy_dynamics.hpp"

using namespace mppi;
using namespace mppi::plugins;

TEST(OptimizerAllocation, IterateAndShiftDoNotAllocate) {
  for (const Weighting weighting : {Weighting::kTotalCost, Weighting::kCostToGo}) {
    for (const std::string mode : {"mirror", "history"}) {
      auto dyn = std::make_shared<DoubleIntegrator>();
      dyn->configure(3, 4.0);
      auto smp = std::make_shared<GaussianSampler>();
      smp->configure_covariance({{1.0, 0.2, 0.0}, {0.2, 1.0, 0.0}, {0.0, 0.0, 0.5}});
      auto cost = std::make_shared<QuadraticGoalCost>();
      cost->configure({1, 1, 1, 0.1, 0.1, 0.1}, {1, 2, 3, 0, 0, 0}, 2.0, 3);
      auto sg = std::make_shared<SavitzkyGolaySmoother>();
      sg->configure(11, 3, mode, 50);
      PipelinePlugins p{dyn, smp, sg, {{cost, 1.0}}, nullptr};
      ControllerSettings s;
      s.rollouts = 200;
      s.horizon = 50;
      s.dt = 0.05;
      s.lambda = 1.0;
      s.threads = 2;
      s.weighting = weighting;
      s.iterations = 2;
      s.visualize_rollouts = 9;  // the recorded rollouts too
      std::string err;
      auto opt = Optimizer::create(s, p, &err);
      ASSERT_TRUE(opt) << err;
      float x[6] = {0, 0, 0, 0, 0, 0};
      opt->iterate(x);  // warm
      opt->shift();
      Reference ref;
      ref.goal.position = {1, 1, 1};
      mppi_test::AllocationScope loop;
      for (int i = 0; i < 20; ++i) {
        opt->set_reference(ref);
        const float* u = opt->iterate(x);
        int recorded = 0;  // what the executive reads for the transport's report every cycle
        EXPECT_NE(opt->rollout_states(&recorded), nullptr);
        EXPECT_NE(opt->nominal_states(), nullptr);
        opt->shift();
        x[3] += u[0] * 0.05f;
      }
      EXPECT_EQ(loop.stop(), 0) << setting_name(weighting) << " " << mode;
      // sanity: the counter works
      mppi_test::AllocationScope probe_scope;
      auto* probe = new int(3);
      EXPECT_EQ(probe_scope.stop(), 1);
      delete probe;
    }
  }
}
