// The `quadrotor_navigation` cost plugin: each term alone, the Q switch, the
// yaw wrap, the map policies, and the vectorised path against the scalar
// reference in navigation_cost_math.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "mppi/voxel_grid.hpp"
#include "quadrotor_dynamics.hpp"
#include "quadrotor_navigation.hpp"

using mppi::BatchView;
using mppi::Cell;
using mppi::plugins::QuadrotorDynamics;
using mppi::plugins::QuadrotorNavigationCost;

namespace {

struct CostFixture {
  QuadrotorDynamics dyn;
  QuadrotorNavigationCost cost;
  mppi::ParameterDeclarer ddecl, decl;
  mppi::VoxelGrid grid;
  mppi::Reference ref;
  explicit CostFixture(bool with_map = false) {
    dyn.declare_parameters(ddecl);
    cost.declare_parameters(decl);
    std::string err;
    EXPECT_TRUE(dyn.init(mppi::InitContext{}, &err)) << err;
    if (with_map) {
      mppi::GridGeometry g;
      g.size = {10, 10, 10};
      g.resolution = {1.0, 1.0, 0.5};
      g.origin = {0.0, 0.0, 0.0};
      grid.reset(g, Cell::kFree);
    }
    ref.goal.position = {5, 5, 2};
    ref.goal.orientation = mppi::Pose::from_yaw({0, 0, 0}, 0.0).orientation;
    ref.speed_limit = 1.5;
    init(with_map);
  }
  void init(bool with_map) {
    mppi::InitContext ctx;
    ctx.instance = "costs.navigation";
    ctx.dynamics = &dyn;
    ctx.map = with_map ? &grid : nullptr;
    ctx.reference_extensions = {"landing"};  // the goal_sequence provider's landing leg flag, index 0
    std::string err;
    ASSERT_TRUE(cost.init(ctx, &err)) << err;
    cost.set_reference(ref);
  }
  void set(const char* name, const mppi::ParamValue& v) {
    decl.find(name)->assign(v);
    cost.refresh();
  }
  // Cost of one state (steps = 1, lanes = 1).
  float eval(const std::vector<float>& x) {
    std::vector<float> xb(12 * 4, 0.f), ub(4 * 4, 0.f);
    for (int i = 0; i < 12; ++i) xb[i * 4] = x[i];
    float out[4] = {-1, -1, -1, -1};
    cost.running_cost(BatchView<const float>{xb.data(), 1, 12, 1, 4},
                      BatchView<const float>{ub.data(), 1, 4, 1, 4}, out, 4);
    EXPECT_EQ(out[1], -1.f);  // only the active lane is written
    return out[0];
  }
  std::vector<float> at_goal() const {
    std::vector<float> x(12, 0.f);
    x[0] = 5; x[1] = 5; x[2] = 2;
    return x;
  }
};

}  // namespace

TEST(QuadCost, AtTheGoalEverythingIsZero) {
  CostFixture f;
  EXPECT_EQ(f.eval(f.at_goal()), 0.f);
}

TEST(QuadCost, GoalTermAloneSlowWeights) {
  CostFixture f;
  auto x = f.at_goal();
  x[0] += 1; x[1] -= 2; x[2] += 0.5f;  // Q_slow = 2.5, 2.5, 5
  EXPECT_NEAR(f.eval(x), 2.5 * 1 + 2.5 * 4 + 5 * 0.25, 1e-4);
  x = f.at_goal();
  x[3] = 0.2f; x[4] = -0.1f;  // phi, theta weights 1
  EXPECT_NEAR(f.eval(x), 0.04 + 0.01, 1e-6);
  x = f.at_goal();
  x[6] = 1.0f; x[11] = 2.0f;  // velocities and rates cost nothing
  EXPECT_NEAR(f.eval(x), 0.0, 1e-6);
}

TEST(QuadCost, QSwitchOnMaxSpeed) {
  CostFixture f;
  auto x = f.at_goal();
  x[0] += 1; x[2] += 1; x[3] = 0.1f;
  f.ref.speed_limit = 1.5;  // <= speed_switch: slow
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 2.5 + 5 + 1 * 0.01, 1e-4);
  f.ref.speed_limit = 2.0;  // fast: 5, 15, 30
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 5 + 15 + 30 * 0.01, 1e-4);
  // The switch itself is a parameter.
  f.set("speed_switch", mppi::ParamValue(2.5));
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 2.5 + 5 + 1 * 0.01, 1e-4);
  // And so are both Q vectors.
  f.set("q_slow", mppi::ParamValue(std::vector<double>{1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(f.eval(x), 1.0, 1e-5);
}

TEST(QuadCost, YawErrorIsWrapped) {
  CostFixture f;
  f.ref.goal.orientation = mppi::Pose::from_yaw({0, 0, 0}, -M_PI + 0.1).orientation;
  f.cost.set_reference(f.ref);
  auto x = f.at_goal();
  x[5] = static_cast<float>(M_PI - 0.1);  // 0.2 rad away across the seam
  EXPECT_NEAR(f.eval(x), 50 * 0.04, 1e-3);
  x[5] = static_cast<float>(-M_PI + 0.1 + 4 * M_PI);  // same heading, two turns later
  EXPECT_NEAR(f.eval(x), 0.0, 1e-3);
  x[5] = static_cast<float>(-M_PI + 0.1 + 0.5);
  EXPECT_NEAR(f.eval(x), 50 * 0.25, 1e-3);
}

TEST(QuadCost, C1GroundAlone) {
  CostFixture f;
  f.ref.goal.position = {5, 5, 0};
  f.cost.set_reference(f.ref);
  auto x = f.at_goal();
  x[2] = -0.05f;
  EXPECT_NEAR(f.eval(x), 1e8 + 5 * 0.0025, 10.0);
  x[2] = 0.05f;
  EXPECT_LT(f.eval(x), 1.0);
  f.set("ground_height", mppi::ParamValue(0.1));
  EXPECT_GE(f.eval(x), 1e8);
  f.set("w_collision", mppi::ParamValue(7.0));
  EXPECT_NEAR(f.eval(x), 7.0 + 5 * 0.0025, 1e-4);
}

TEST(QuadCost, C1VoxelAloneAndNullMap) {
  CostFixture f(true);
  f.grid.set(7, 5, 4, Cell::kOccupied);  // x in [7,8), y in [5,6), z in [2,2.5)
  auto x = f.at_goal();
  x[0] = 7.5f; x[1] = 5.5f; x[2] = 2.2f;
  const float goal = 2.5f * 2.5f * 2.5f / 2.5f * 0 + 2.5f * 6.25f + 2.5f * 0.25f + 5 * 0.04f;
  EXPECT_NEAR(f.eval(x), 1e8 + goal, 16.0);
  x[2] = 2.6f;  // the layer above is free
  EXPECT_NEAR(f.eval(x), 2.5f * 6.25f + 2.5f * 0.25f + 5 * 0.36f, 1e-3);
  // Without a map only the ground counts.
  CostFixture g(false);
  x[2] = 2.2f;
  EXPECT_LT(g.eval(x), 1e3);
}

TEST(QuadCost, UnknownCellPolicies) {
  CostFixture f(true);
  f.grid.set(5, 5, 4, Cell::kUnknown);
  auto x = f.at_goal();
  x[2] = 2.2f;
  const float goal = 5 * 0.04f;
  EXPECT_NEAR(f.eval(x), goal, 1e-4);  // free (the paper: only occupied cells collide)
  f.set("unknown_policy", mppi::ParamValue(std::string("occupied")));
  EXPECT_NEAR(f.eval(x), 1e8, 16);
  f.set("unknown_policy", mppi::ParamValue(std::string("penalty")));
  f.set("unknown_penalty", mppi::ParamValue(250.0));
  EXPECT_NEAR(f.eval(x), 250 + goal, 1e-3);
  // Points outside the grid take the grid's outside value through the same policy.
  f.grid.set_outside(Cell::kUnknown);
  auto out = f.at_goal();
  out[0] = -3.f;
  EXPECT_NEAR(f.eval(out), 2.5f * 64 + 250, 1e-2);
  f.grid.set_outside(Cell::kOccupied);
  EXPECT_GE(f.eval(out), 1e8);
}

TEST(QuadCost, C2EachConditionAlone) {
  CostFixture f;
  auto base = f.at_goal();
  auto x = base;
  x[6] = 1.2f; x[7] = 1.0f;  // |v| = 1.56 > 1.5
  EXPECT_NEAR(f.eval(x), 1e5, 1e-2);
  x[7] = 0.8f;  // |v| = 1.44
  EXPECT_NEAR(f.eval(x), 0.0, 1e-4);
  f.ref.speed_limit = 1.0;  // v_max comes from the reference
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 1e5, 1e-2);
  f.ref.speed_limit = 1.5;
  f.cost.set_reference(f.ref);
  x = base;
  x[3] = 1.5f;  // |cos phi| = 0.07
  EXPECT_NEAR(f.eval(x), 1e5 + 2.25, 1e-2);
  x[3] = 1.4f;  // 0.17: fine
  EXPECT_NEAR(f.eval(x), 1.96, 1e-3);
  x = base;
  x[4] = -1.5f;
  EXPECT_NEAR(f.eval(x), 1e5 + 2.25, 1e-2);
  x[4] = static_cast<float>(M_PI);  // upside down but |cos| = 1: not this condition
  EXPECT_NEAR(f.eval(x), M_PI * M_PI, 1e-2);
  x = base;
  x[2] = 8.6f;  // above the ceiling
  f.ref.goal.position = {5, 5, 8.6};
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 1e5, 1e-2);
  // C2 is one indicator: two violations still cost w_limits once.
  x[6] = 3.f;
  EXPECT_NEAR(f.eval(x), 1e5, 1e-2);
  f.set("w_limits", mppi::ParamValue(3.0));
  EXPECT_NEAR(f.eval(x), 3.0, 1e-4);
}

TEST(QuadCost, CollisionRadiusSamplesAroundTheCentre) {
  CostFixture f(true);
  f.grid.set(6, 5, 4, Cell::kOccupied);  // x in [6,7)
  auto x = f.at_goal();
  x[0] = 5.8f; x[1] = 5.5f; x[2] = 2.2f;
  EXPECT_LT(f.eval(x), 1e3);  // centre only (default)
  f.set("collision_radius", mppi::ParamValue(0.3));
  EXPECT_GE(f.eval(x), 1e8);
  x[0] = 5.6f;
  EXPECT_LT(f.eval(x), 1e3);
}

TEST(QuadCost, ClearanceRingAddsTheOccupiedShare) {
  CostFixture f(true);
  f.grid.set(6, 5, 4, Cell::kOccupied);  // x in [6,7), y in [5,6), z in [2,2.5)
  auto x = f.at_goal();
  x[0] = 5.5f; x[1] = 5.5f; x[2] = 2.2f;
  const float base = f.eval(x);
  EXPECT_LT(base, 1e3);
  f.set("w_clearance", mppi::ParamValue(1000.0));
  EXPECT_EQ(f.eval(x), base);  // clearance_radius 0: off
  f.set("clearance_radius", mppi::ParamValue(0.6));
  // Of the 10 points at 0.6 m only +x (6.1, 5.5) is in the occupied cell.
  EXPECT_NEAR(f.eval(x), base + 100.f, 1e-2);
  // Nearer: +x and the two diagonals ahead (6.12, 5.5 +- 0.42).
  x[0] = 5.7f;
  f.set("w_clearance", mppi::ParamValue(0.0));
  const float base2 = f.eval(x);
  f.set("w_clearance", mppi::ParamValue(1000.0));
  EXPECT_NEAR(f.eval(x), base2 + 300.f, 1e-2);
  // Further than the ring: nothing.
  x[0] = 5.3f;
  f.set("w_clearance", mppi::ParamValue(0.0));
  const float base3 = f.eval(x);
  f.set("w_clearance", mppi::ParamValue(1000.0));
  EXPECT_EQ(f.eval(x), base3);
  // Unknown cells count as the unknown policy says (free here: nothing; occupied: counted).
  f.grid.set(6, 5, 4, Cell::kUnknown);
  x[0] = 5.5f;
  f.set("w_clearance", mppi::ParamValue(0.0));
  const float base4 = f.eval(x);
  f.set("w_clearance", mppi::ParamValue(1000.0));
  EXPECT_EQ(f.eval(x), base4);
}

TEST(QuadCost, CollisionSpeedMakesFastCrossingsCostMore) {
  CostFixture f(true);
  f.grid.set(5, 5, 4, Cell::kOccupied);  // the goal's cell
  auto x = f.at_goal();
  x[2] = 2.2f;
  x[6] = 1.0f;  // vx
  f.ref.speed_limit = 5.0;
  f.cost.set_reference(f.ref);
  const float slow = f.eval(x);
  EXPECT_GE(slow, 1e8);
  x[6] = 3.0f;
  const float fast = f.eval(x);
  EXPECT_NEAR(fast - slow, 0.f, 1e3);  // off: one w_collision whatever the speed (+ the velocity weight)
  f.set("collision_speed", mppi::ParamValue(0.5));
  x[6] = 1.0f;
  EXPECT_NEAR(f.eval(x), slow + 1e8f * 4.f, 1e3 + 1e8 * 1e-6);
  x[6] = 3.0f;
  EXPECT_NEAR(f.eval(x), fast + 1e8f * 36.f, 1e3 + 4e9 * 1e-6);
  // Crossing a 1 m cell: (1 + v^2 / v_c^2) / v is least at v = v_c, so crossing at 0.5 m/s costs less than at 3 m/s.
  auto crossing = [&](float v) {
    x[6] = v;
    return f.eval(x) / v;
  };
  EXPECT_LT(crossing(0.5f), crossing(3.0f));
  EXPECT_LT(crossing(0.5f), crossing(0.2f));
}

TEST(QuadCost, NonFiniteStatesGetAFiniteLargeCost) {
  CostFixture f(true);
  auto x = f.at_goal();
  x[0] = std::nanf("");
  const float c = f.eval(x);
  EXPECT_TRUE(std::isfinite(c));
  EXPECT_NEAR(c, 1e8 + 1e5, 16);
  x = f.at_goal();
  x[2] = INFINITY;
  EXPECT_NEAR(f.eval(x), 1e8 + 1e5, 16);
}

TEST(QuadCost, TerminalCost) {
  CostFixture f;
  auto x = f.at_goal();
  x[0] += 2;
  std::vector<float> xb(12 * 2, 0.f);
  for (int i = 0; i < 12; ++i) xb[i * 2] = xb[i * 2 + 1] = x[i];
  xb[0 * 2 + 1] = 5;  // lane 1 at the goal
  float out[2] = {-1, -1};
  f.cost.terminal_cost(BatchView<const float>{xb.data(), 1, 12, 2, 2}, out);
  EXPECT_EQ(out[0], 0.f);  // default terminal_weight 0 (the paper)
  EXPECT_EQ(out[1], 0.f);
  f.set("terminal_weight", mppi::ParamValue(3.0));
  f.cost.terminal_cost(BatchView<const float>{xb.data(), 1, 12, 2, 2}, out);
  EXPECT_NEAR(out[0], 3 * 2.5 * 4, 1e-4);
  EXPECT_NEAR(out[1], 0.f, 1e-6);
}

TEST(QuadCost, VectorisedPathMatchesScalarReference) {
  for (int policy = 0; policy < 3; ++policy) {
    CostFixture f(true);
    const char* names[] = {"free", "occupied", "penalty"};
    f.set("unknown_policy", mppi::ParamValue(std::string(names[policy])));
    f.grid.set_outside(Cell::kUnknown);
    std::mt19937 rng(17 + policy);
    std::uniform_int_distribution<int> cell(-1, 1);
    for (int iz = 0; iz < 10; ++iz)
      for (int iy = 0; iy < 10; ++iy)
        for (int ix = 0; ix < 10; ++ix) f.grid.set(ix, iy, iz, static_cast<Cell>(cell(rng)));
    f.ref.goal.orientation = mppi::Pose::from_yaw({0, 0, 0}, 2.5).orientation;
    f.ref.speed_limit = policy == 1 ? 2.0 : 1.5;
    f.cost.set_reference(f.ref);
    const int T = 3, lanes = 150, stride = 152;
    std::vector<float> xb(static_cast<size_t>(T) * 12 * stride), ub(static_cast<size_t>(T) * 4 * stride);
    BatchView<float> X{xb.data(), T, 12, lanes, stride};
    std::uniform_real_distribution<float> p(-1, 11), z(-0.5f, 9.f), a(-1.6f, 1.6f), yaw(-8, 8),
        v(-1.5f, 1.5f);
    for (int t = 0; t < T; ++t)
      for (int l = 0; l < lanes; ++l) {
        X(t, 0, l) = p(rng); X(t, 1, l) = p(rng); X(t, 2, l) = z(rng);
        X(t, 3, l) = a(rng); X(t, 4, l) = a(rng); X(t, 5, l) = yaw(rng);
        for (int i = 6; i < 12; ++i) X(t, i, l) = v(rng);
      }
    std::vector<float> out(static_cast<size_t>(T) * stride, -7.f);
    f.cost.running_cost(BatchView<const float>{xb.data(), T, 12, lanes, stride},
                        BatchView<const float>{ub.data(), T, 4, lanes, stride}, out.data(), stride);
    int collided = 0, limited = 0;
    for (int t = 0; t < T; ++t) {
      for (int l = 0; l < lanes; ++l) {
        float xs[12];
        for (int i = 0; i < 12; ++i) xs[i] = X(t, i, l);
        const int c = static_cast<int>(f.grid.at_point(xs[0], xs[1], xs[2]));
        const float ref = mppi::quad::nav_state_cost(f.cost.nav_params(), xs, c);
        const float got = out[static_cast<size_t>(t) * stride + l];
        // Same formula, same order: the vectorised path is exact.
        EXPECT_EQ(got, ref) << "t " << t << " lane " << l;
        collided += ref >= 1e8f;
        limited += std::fmod(ref, 1e8f) >= 1e5f;
      }
      for (int l = lanes; l < stride; ++l) EXPECT_EQ(out[static_cast<size_t>(t) * stride + l], -7.f);
    }
    EXPECT_GT(collided, 20);
    EXPECT_GT(limited, 20);
  }
}

TEST(QuadCost, RejectsAModelThatIsNotTheQuadrotor) {
  struct Tiny : mppi::Dynamics {
    mppi::VectorSpec s{{{"x", "m", ""}, {"v", "m/s", ""}}};
    const mppi::VectorSpec& state_spec() const override { return s; }
    const mppi::VectorSpec& control_spec() const override { return s; }
    void step(const BatchView<const float>&, const BatchView<const float>&, float,
              const BatchView<float>&) const override {}
  } tiny;
  QuadrotorNavigationCost cost;
  mppi::ParameterDeclarer decl;
  cost.declare_parameters(decl);
  mppi::InitContext ctx;
  ctx.instance = "costs.nav";
  ctx.dynamics = &tiny;
  std::string err;
  EXPECT_FALSE(cost.init(ctx, &err));
  EXPECT_NE(err.find("costs.nav"), std::string::npos) << err;
  EXPECT_NE(err.find("12-state"), std::string::npos) << err;
  // ceiling below ground is rejected
  QuadrotorNavigationCost c2;
  mppi::ParameterDeclarer d2;
  c2.declare_parameters(d2);
  d2.find("ceiling")->assign(mppi::ParamValue(-1.0));
  EXPECT_FALSE(c2.init(mppi::InitContext{}, &err));
  EXPECT_NE(err.find("ceiling"), std::string::npos) << err;
}

TEST(QuadCost, CosThresholdWithoutCosine) {
  const float th = static_cast<float>(std::acos(0.1));
  int checked = 0;
  for (double a = -20.0; a < 20.0; a += 0.000913) {
    const float x = static_cast<float>(a);
    const double c = std::fabs(std::cos(static_cast<double>(x)));
    if (std::fabs(c - 0.1) < 1e-5) continue;  // too close to call in float
    EXPECT_EQ(mppi::quad::cos_abs_below(x, th), c < 0.1) << x;
    ++checked;
  }
  EXPECT_GT(checked, 40000);
  EXPECT_FALSE(mppi::quad::cos_abs_below(std::nanf(""), th));
}

TEST(QuadCost, DynamicParameterChangeTakesEffect) {
  CostFixture f;
  auto x = f.at_goal();
  x[2] = 8.7f;  // above the ceiling
  f.ref.goal.position = {5, 5, 8.7};
  f.cost.set_reference(f.ref);
  EXPECT_NEAR(f.eval(x), 1e5, 1e-2);
  EXPECT_TRUE(f.decl.find("w_limits")->dynamic);
  f.decl.find("w_limits")->assign(mppi::ParamValue(42.0));
  std::string err;
  ASSERT_TRUE(f.cost.parameter_changed("w_limits", &err)) << err;
  EXPECT_NEAR(f.eval(x), 42.0, 1e-4);
  EXPECT_FALSE(f.decl.find("unknown_policy")->dynamic);
}

// goal_linear_beyond: the horizontal goal part is quadratic up to D, then grows
// linearly (value and slope continuous); z and the other terms stay quadratic.
TEST(QuadCost, GoalLinearTailBeyondD) {
  CostFixture f;
  auto x = f.at_goal();
  x[0] += 10.f;  // 10 m along x: paper 2.5 * 100
  EXPECT_NEAR(f.eval(x), 250.0, 1e-3);
  f.set("goal_linear_beyond", mppi::ParamValue(2.0));
  f.cost.set_reference(f.ref);
  const double lin = 2.5 * 4.0;  // q_x D^2
  EXPECT_NEAR(f.eval(x), 2.0 * std::sqrt(250.0 * lin) - lin, 1e-3);  // 90, not 250
  auto y = f.at_goal();
  y[0] += 1.f;  // inside D: unchanged
  EXPECT_NEAR(f.eval(y), 2.5, 1e-5);
  y = f.at_goal();
  y[2] += 2.f;  // z is not part of the tail
  EXPECT_NEAR(f.eval(y), 5.0 * 4.0, 1e-4);
  // Continuity at the knee and a slope of 2 q_x D per metre beyond it.
  auto a = f.at_goal(), b = f.at_goal();
  a[0] += 2.f; b[0] += 2.001f;
  EXPECT_NEAR(f.eval(a), 10.0, 1e-3);
  EXPECT_NEAR((f.eval(b) - f.eval(a)) / 0.001, 2 * 2.5 * 2.0, 0.2);
  // The vectorised path equals the scalar reference.
  float xs[12];
  for (int i = 0; i < 12; ++i) xs[i] = x[i];
  EXPECT_EQ(f.eval(x), mppi::quad::nav_state_cost(f.cost.nav_params(), xs, 0));
}

// ground_clearance: C1 below ground_height + clearance, except on the landing leg.
TEST(QuadCost, GroundClearanceExceptWhileLanding) {
  CostFixture f;
  f.ref.goal.position = {5, 5, 0.3};
  f.cost.set_reference(f.ref);
  auto x = f.at_goal();
  x[2] = 0.3f;
  EXPECT_LT(f.eval(x), 1.0);
  f.set("ground_clearance", mppi::ParamValue(0.4));
  f.cost.set_reference(f.ref);
  EXPECT_GE(f.eval(x), 1e8f);
  x[2] = 0.45f;
  EXPECT_LT(f.eval(x), 1.0);
  f.ref.extension[0] = 1.f;  // on the landing leg
  f.cost.set_reference(f.ref);
  x[2] = 0.3f;
  EXPECT_LT(f.eval(x), 1.0);
  x[2] = -0.01f;
  EXPECT_GE(f.eval(x), 1e8f);
}
