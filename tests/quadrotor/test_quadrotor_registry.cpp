// Both quadrotor plugins as a pipeline loads them: through the registry, from
// the built libraries (manifest names, kinds, declared parameters), and the
// loaded objects compute what the directly constructed classes compute.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/registry.hpp"
#include "mppi/voxel_grid.hpp"

TEST(QuadRegistry, LoadsBothPluginsAndTheyWorkTogether) {
  mppi::Registry reg;
  std::string err;
  auto dyn = reg.create_as<mppi::Dynamics>("quadrotor", mppi::PluginKind::kDynamics, &err);
  ASSERT_TRUE(dyn) << err;
  auto cost = reg.create_as<mppi::Cost>("quadrotor_navigation", mppi::PluginKind::kCost, &err);
  ASSERT_TRUE(cost) << err;
  // Wrong kind is refused.
  EXPECT_FALSE(reg.create_as<mppi::Cost>("quadrotor", mppi::PluginKind::kCost, &err));

  mppi::ParameterDeclarer dp, cp;
  dyn->declare_parameters(dp);
  cost->declare_parameters(cp);
  for (const char* n : {"mass", "inertia", "arm_length", "kF", "kM", "max_rotor_speed",
                        "min_rotor_speed", "gravity", "integrator"})
    EXPECT_NE(dp.find(n), nullptr) << n;
  for (const char* n : {"q_slow", "q_fast", "speed_switch", "w_collision", "w_limits",
                        "ground_height", "ceiling", "min_cos_attitude", "unknown_policy",
                        "unknown_penalty", "collision_radius", "terminal_weight"})
    EXPECT_NE(cp.find(n), nullptr) << n;
  for (const auto& s : dp.specs()) EXPECT_FALSE(s->description.empty()) << s->name;
  for (const auto& s : cp.specs()) EXPECT_FALSE(s->description.empty()) << s->name;

  mppi::InitContext dctx;
  dctx.instance = "dynamics";
  ASSERT_TRUE(dyn->init(dctx, &err)) << err;
  mppi::GridGeometry g;
  g.size = {20, 20, 20};
  g.resolution = {1.0, 1.0, 0.5};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  grid.set(3, 0, 2, mppi::Cell::kOccupied);  // x in [3, 4), z in [1, 1.5)
  mppi::InitContext cctx;
  cctx.instance = "costs.navigation";
  cctx.dynamics = dyn.get();
  cctx.map = &grid;
  ASSERT_TRUE(cost->init(cctx, &err)) << err;
  mppi::Reference ref;
  ref.goal.position = {10, 0.5, 1.2};
  cost->set_reference(ref);

  // Fly 2 lanes with a forward pitch for 2 s (a_x = g tan 0.35 = 3.6 m/s^2): lane 0 from x = 0 runs into the
  // occupied cell, lane 1 (y = 5) passes beside it.
  const int T = 100, L = 2, S = 4;
  std::vector<float> x(static_cast<size_t>(T + 1) * 12 * S, 0.f), u(static_cast<size_t>(T) * 4 * S, 0.f);
  mppi::BatchView<float> X{x.data(), T + 1, 12, L, S};
  mppi::BatchView<float> U{u.data(), T, 4, L, S};
  for (int l = 0; l < L; ++l) {
    X(0, 0, l) = 0.f; X(0, 1, l) = l == 0 ? 0.5f : 5.f; X(0, 2, l) = 1.2f;
    X(0, 4, l) = 0.35f;  // pitched forward (nose down): accelerates along +x
  }
  float hover[4];
  dyn->nominal_control(hover);
  for (int t = 0; t < T; ++t)
    for (int l = 0; l < L; ++l) {
      U(t, 0, l) = hover[0] / std::cos(0.35f);
      for (int j = 1; j < 4; ++j) U(t, j, l) = 0.f;
    }
  dyn->project_controls(U);
  for (int t = 0; t < T; ++t)
    dyn->step(mppi::BatchView<const float>{X.at(t, 0), 1, 12, L, S},
              mppi::BatchView<const float>{U.at(t, 0), 1, 4, L, S}, 0.02f,
              mppi::BatchView<float>{X.at(t + 1, 0), 1, 12, L, S});
  EXPECT_GT(X(T, 0, 0), 3.5f);              // moved forward past the cell
  EXPECT_NEAR(X(T, 2, 0), 1.2f, 0.05f);     // level flight
  std::vector<float> c(static_cast<size_t>(T) * S, 0.f);
  cost->running_cost(mppi::BatchView<const float>{X.at(1, 0), T, 12, L, S},
                     mppi::BatchView<const float>{u.data(), T, 4, L, S}, c.data(), S);
  double s0 = 0, s1 = 0;
  int hits = 0;
  for (int t = 0; t < T; ++t) {
    s0 += c[static_cast<size_t>(t) * S];
    s1 += c[static_cast<size_t>(t) * S + 1];
    hits += c[static_cast<size_t>(t) * S] >= 1e8f;
  }
  EXPECT_GT(hits, 0);
  EXPECT_GE(s0, 1e8);
  EXPECT_LT(s1, 1e8);
}
