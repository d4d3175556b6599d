// Random forests: count, spatial uniformity, determinism per seed, gaps and keep-outs.
#include <gtest/gtest.h>

#include <cmath>

#include "mppi/ground_world/forest.hpp"

namespace gw = mppi::ground_world;

namespace {
gw::ForestParams literature_forest(double density, std::uint64_t seed) {
  gw::ForestParams p;
  p.area = {0, -20, 60, 20};
  p.density = density;
  p.r_min = 0.25;
  p.r_max = 0.5;
  p.min_gap = 0.6;
  p.keep_out = {{{0, 0}, 2.0}, {{55, 5}, 2.0}};
  p.seed = seed;
  return p;
}
}  // namespace

TEST(GroundWorldForest, DensityGapsAndKeepOuts) {
  for (double density : {0.1, 0.2}) {
    gw::Forest f;
    std::string err;
    const auto p = literature_forest(density, 11);
    ASSERT_TRUE(gw::generate_forest(p, &f, &err)) << err;
    const double area = 60.0 * 40.0;
    EXPECT_EQ(f.requested, static_cast<std::size_t>(std::round(density * area)));
    ASSERT_EQ(f.trees.size(), f.requested);
    // Uniform over the area: each of the 4 x 2 windows of 15 m x 20 m holds
    // its share within 35 % (binomial, n = 240 or 480 trees).
    int counts[4][2] = {};
    for (const auto& t : f.trees) {
      EXPECT_GE(t.center.x, 0.0);
      EXPECT_LT(t.center.x, 60.0);
      EXPECT_GE(t.radius, 0.25);
      EXPECT_LE(t.radius, 0.5);
      counts[std::min(3, static_cast<int>(t.center.x / 15.0))][t.center.y < 0 ? 0 : 1]++;
    }
    const double share = f.trees.size() / 8.0;
    for (auto& row : counts)
      for (int c : row) EXPECT_NEAR(c, share, 0.35 * share) << "density " << density;
    // Gaps and keep-outs.
    for (std::size_t i = 0; i < f.trees.size(); ++i) {
      const auto& a = f.trees[i];
      for (const auto& k : p.keep_out)
        EXPECT_GE(std::hypot(a.center.x - k.center.x, a.center.y - k.center.y), k.radius + a.radius);
      for (std::size_t j = i + 1; j < f.trees.size(); ++j) {
        const auto& b = f.trees[j];
        EXPECT_GE(std::hypot(a.center.x - b.center.x, a.center.y - b.center.y), a.radius + b.radius + p.min_gap)
            << i << " " << j;
      }
    }
  }
}

TEST(GroundWorldForest, DeterministicPerSeed) {
  gw::Forest a, b, c;
  std::string err;
  ASSERT_TRUE(gw::generate_forest(literature_forest(0.1, 5), &a, &err)) << err;
  ASSERT_TRUE(gw::generate_forest(literature_forest(0.1, 5), &b, &err)) << err;
  ASSERT_TRUE(gw::generate_forest(literature_forest(0.1, 6), &c, &err)) << err;
  ASSERT_EQ(a.trees.size(), b.trees.size());
  int same_as_other_seed = 0;
  for (std::size_t i = 0; i < a.trees.size(); ++i) {
    EXPECT_EQ(a.trees[i].center.x, b.trees[i].center.x);
    EXPECT_EQ(a.trees[i].center.y, b.trees[i].center.y);
    EXPECT_EQ(a.trees[i].radius, b.trees[i].radius);
    same_as_other_seed += a.trees[i].center.x == c.trees[i].center.x;
  }
  EXPECT_EQ(same_as_other_seed, 0);
  // The documented stream: the first candidate of seed 5 is the uniforms below.
  // (the first tree is candidate 0 unless a keep-out rejected it)
  const double u0 = gw::forest_uniform(5, 0, 0), u1 = gw::forest_uniform(5, 0, 1);
  EXPECT_GE(u0, 0.0);
  EXPECT_LT(u0, 1.0);
  const double x0 = 0 + u0 * 60, y0 = -20 + u1 * 40;
  if (std::hypot(x0, y0) > 2.5 && std::hypot(x0 - 55, y0 - 5) > 2.5) {
    EXPECT_EQ(a.trees[0].center.x, x0);
    EXPECT_EQ(a.trees[0].center.y, y0);
  }
}

TEST(GroundWorldForest, UniformStreamIsUniform) {
  // Mean and variance of 20000 draws: 1/2 and 1/12 within 3 %.
  double s = 0, s2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = gw::forest_uniform(99, i, i % 3);
    s += u;
    s2 += u * u;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 0.015);
  EXPECT_NEAR(var, 1.0 / 12.0, 0.03 / 12.0 * 3);
}

TEST(GroundWorldForest, ValidationAndOvercrowding) {
  gw::ForestParams p = literature_forest(0.1, 1);
  gw::Forest f;
  std::string err;
  p.r_min = -1;
  EXPECT_FALSE(gw::generate_forest(p, &f, &err));
  EXPECT_EQ(err.rfind("forest r_min: must be > 0", 0), 0u) << err;
  p = literature_forest(0.1, 1);
  p.r_max = 0.1;
  EXPECT_FALSE(gw::generate_forest(p, &f, &err));
  EXPECT_NE(err.find("r_max"), std::string::npos) << err;
  p = literature_forest(-0.1, 1);
  EXPECT_FALSE(gw::generate_forest(p, &f, &err));
  EXPECT_NE(err.find("density"), std::string::npos) << err;
  p = literature_forest(5.0, 1);  // 5 trees/m^2 of 0.25-0.5 m trunks cannot fit
  EXPECT_FALSE(gw::generate_forest(p, &f, &err));
  EXPECT_NE(err.find("lower the density"), std::string::npos) << err;
  EXPECT_TRUE(f.trees.empty());
  p = literature_forest(0.0, 1);
  ASSERT_TRUE(gw::generate_forest(p, &f, &err)) << err;
  EXPECT_TRUE(f.trees.empty());
  gw::World2D w;
  EXPECT_EQ(gw::add_forest(f, &w), gw::World2D::kNone);
}
