// The `forest` map source: lattice cells, horizontal layers, goals, exact
// distance, random layouts and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "forest.hpp"
#include "common/maps_test_util.hpp"
#include "mppi/mission.hpp"

using mppi::Cell;
using mppi::InitContext;
using mppi::MissionSpec;
using mppi::ParameterDeclarer;
using mppi::maps::ForestSource;
using maps_test::set_param;
using S = std::string;
using V = std::vector<double>;

namespace {

MissionSpec paper_mission() {
  MissionSpec m;
  m.start_position = {0.0, 0.0, 0.0};
  m.goals = {{23, 38, 1.5}, {40, 23, 4}, {22, 0, 8}, {0, 22, 5}};
  return m;
}

struct Forest {
  ForestSource src;
  ParameterDeclarer decl;
  MissionSpec mission = paper_mission();
  bool land = true;  ///< the reference provider's landing leg (goal_sequence's extension values)
  mppi::Reference ref;
  Forest() { src.declare_parameters(decl); }
  bool init(std::string* err, bool with_mission = true) {
    InitContext ctx;
    ctx.instance = "world";
    ctx.seed = 7;
    ctx.mission = with_mission ? &mission : nullptr;
    ctx.reference_extensions = {"landing", "land_at_end", "landing_height"};
    ref.extension[1] = land ? 1.f : 0.f;
    ref.extension[2] = 0.f;
    ctx.reference = &ref;
    return src.init(ctx, err);
  }
};

}  // namespace

TEST(Forest, Paper2dGrid) {
  Forest f;
  std::string err;
  ASSERT_TRUE(f.init(&err)) << err;
  const auto& g = f.src.grid();
  // 40 x 40 m forest, 1 m margin, aligned so cylinder axes are cell centres.
  EXPECT_EQ(g.nx(), 43);
  EXPECT_EQ(g.ny(), 43);
  EXPECT_EQ(g.nz(), 43);  // 8.5 m at 0.2 m: the paper's 43 layers
  EXPECT_DOUBLE_EQ(g.geometry().origin[0], -1.5);
  EXPECT_DOUBLE_EQ(g.geometry().origin[1], -1.5);
  EXPECT_DOUBLE_EQ(g.geometry().origin[2], 0.0);
  EXPECT_EQ(f.src.world().cylinders().size(), 100u);  // 10 x 10 at 2, 6, ..., 38
  // One cell per cylinder per layer (0.16 + 0.27 < 0.5).
  EXPECT_EQ(g.count(Cell::kOccupied), 100u * 43u);
  for (double x = 2; x <= 38; x += 4)
    for (double y = 2; y <= 38; y += 4)
      for (double z : {0.1, 1.5, 4.0, 8.45}) {
        EXPECT_EQ(g.at_point(x, y, z), Cell::kOccupied) << x << " " << y << " " << z;
        EXPECT_EQ(g.at_point(x + 0.6, y, z), Cell::kFree);
        EXPECT_EQ(g.at_point(x, y - 0.6, z), Cell::kFree);
      }
  EXPECT_EQ(g.at_point(0, 0, 1), Cell::kFree);
  EXPECT_EQ(g.at_point(4, 4, 1), Cell::kFree);
  // Goals and start are free.
  for (const auto& goal : f.mission.goals) EXPECT_EQ(g.at_point(goal.position[0], goal.position[1], goal.position[2]), Cell::kFree);
  // Every goal is inside the map (G2-G4 lie on the forest's edge).
  for (const auto& goal : f.mission.goals) EXPECT_TRUE(g.contains_point(goal.position[0], goal.position[1], goal.position[2]));
  EXPECT_EQ(g.outside(), Cell::kFree);

  // initialize() hands the same grid to the pipeline.
  mppi::VoxelGrid out;
  f.src.initialize(out);
  EXPECT_EQ(out.geometry(), g.geometry());
  EXPECT_EQ(std::memcmp(out.data(), g.data(), g.cell_count()), 0);
  EXPECT_TRUE(out.all_dirty());
  ASSERT_NE(f.src.geometry(), nullptr);
}

TEST(Forest, Paper3dHorizontalLayers) {
  Forest f;
  ASSERT_TRUE(set_param(f.decl, "mode", S("3d")));
  std::string err;
  ASSERT_TRUE(f.init(&err)) << err;
  const auto& g = f.src.grid();
  const auto& cyl = f.src.world().cylinders();
  EXPECT_EQ(cyl.size(), 100u + 2u * 11u);  // bars at y = 0, 4, ..., 40 at z = 3 and 6
  int bars = 0;
  for (const auto& c : cyl)
    if (c.axis == 0) {
      ++bars;
      EXPECT_TRUE(c.a[2] == 3.0 || c.a[2] == 6.0);
      EXPECT_DOUBLE_EQ(c.a[0], 0.0);
      EXPECT_DOUBLE_EQ(c.b[0], 40.0);
    }
  EXPECT_EQ(bars, 22);
  // Bars: cells touched by the inflated radius (0.43 m) around z = 3 and 6.
  for (double y = 0; y <= 40; y += 4)
    for (double x : {0.0, 1.0, 13.0, 39.9}) {
      for (double z : {2.6, 3.0, 3.42, 5.6, 6.0, 6.42}) EXPECT_EQ(g.at_point(x, y, z), Cell::kOccupied) << x << " " << y << " " << z;
      for (double z : {2.3, 3.7, 5.3, 6.7, 1.0, 4.5, 8.0}) EXPECT_EQ(g.at_point(x, y, z), Cell::kFree) << x << " " << y << " " << z;
    }
  // Layers 12..17 (2.4 .. 3.6 m) hold the z = 3 bars: exactly 6 layers.
  int iz_lo = 99, iz_hi = -1;
  int ix, iy, iz;
  ASSERT_TRUE(g.world_to_index(1.0, 4.0, 0.0, &ix, &iy, &iz));
  for (int k = 0; k < 25; ++k)
    if (g.at(ix, iy, k) == Cell::kOccupied) { iz_lo = std::min(iz_lo, k); iz_hi = std::max(iz_hi, k); }
  EXPECT_EQ(iz_lo, 12);
  EXPECT_EQ(iz_hi, 17);
  // Vertical cylinders are still there and goals are free.
  EXPECT_EQ(g.at_point(22, 38, 1.5), Cell::kOccupied);
  for (const auto& goal : f.mission.goals) EXPECT_EQ(g.at_point(goal.position[0], goal.position[1], goal.position[2]), Cell::kFree);
  // The landing column below G4 (0, 22) is clear all the way down.
  for (double z = 0.1; z < 5.0; z += 0.2) EXPECT_EQ(g.at_point(0, 22, z), Cell::kFree) << z;
  // Axis y puts the bars along y.
  Forest fy;
  ASSERT_TRUE(set_param(fy.decl, "mode", S("3d")));
  ASSERT_TRUE(set_param(fy.decl, "horizontal_axis", S("y")));
  ASSERT_TRUE(set_param(fy.decl, "horizontal_heights", V{4.0}));
  ASSERT_TRUE(set_param(fy.decl, "horizontal_offset", 1.0));
  ASSERT_TRUE(fy.init(&err, false)) << err;
  EXPECT_EQ(fy.src.world().cylinders().size(), 110u);  // x = 1, 5, ..., 37
  EXPECT_EQ(fy.src.grid().at_point(1.0, 17.3, 4.0), Cell::kOccupied);
  EXPECT_EQ(fy.src.grid().at_point(3.0, 17.3, 4.0), Cell::kFree);
}

TEST(Forest, ExactDistance) {
  Forest f;
  ASSERT_TRUE(set_param(f.decl, "mode", S("3d")));
  std::string err;
  ASSERT_TRUE(f.init(&err)) << err;
  const mppi::WorldGeometry& w = *f.src.geometry();
  auto d = [&](double x, double y, double z) { const double p[3] = {x, y, z}; return w.distance(p); };
  EXPECT_NEAR(d(4, 2, 4.5), 2.0 - 0.16, 1e-12);            // between two vertical cylinders
  EXPECT_NEAR(d(2.1, 2, 4.5), -0.06, 1e-12);               // inside one
  EXPECT_NEAR(d(0.5, 0.5, 4.5), std::hypot(0.5, 1.5) - 0.16, 1e-12);   // a bar at y = 0 is nearest
  EXPECT_NEAR(d(0, 0, 0.3), 0.3, 1e-12);                   // the ground is nearest
  EXPECT_NEAR(d(1, 0, 3.5), 0.5 - 0.16, 1e-12);            // above a horizontal bar
  EXPECT_NEAR(d(41, 0, 3), 1.0, 1e-12);                    // beyond the bar's end face
  EXPECT_NEAR(d(41, 1, 3), std::hypot(1.0 - 0.16, 1.0), 1e-12);  // beyond its rim
  EXPECT_NEAR(d(2, 2, 9.5), 1.0, 1e-12);                   // above a vertical cylinder's top
  EXPECT_NEAR(d(0, 0, -0.2), -0.2, 1e-12);                 // below ground
  const double p[3] = {4, 2, 4.5};
  EXPECT_TRUE(w.collides(p, 1.9));
  EXPECT_FALSE(w.collides(p, 1.8));
  const auto b = w.bounds();
  EXPECT_DOUBLE_EQ(b[0], -1.5);
  EXPECT_DOUBLE_EQ(b[3], 41.5);
  EXPECT_NEAR(b[5], 8.6, 1e-12);
  const auto prim = w.primitives();
  ASSERT_EQ(prim.size(), 123u);
  EXPECT_EQ(prim[0], "cylinder 2 2 0 2 2 8.5 0.16");
  EXPECT_EQ(prim[100], "cylinder 0 0 3 40 0 3 0.16");
  EXPECT_EQ(prim.back(), "ground 0");
  // Free cells keep their centre at least `inflation` from every cylinder;
  // cells whose centre is inside a cylinder are occupied.
  const auto& g = f.src.grid();
  for (int iz = 1; iz < g.nz(); iz += 4)
    for (int iy = 0; iy < g.ny(); ++iy)
      for (int ix = 0; ix < g.nx(); ++ix) {
        const auto c = g.center(ix, iy, iz);
        const double dist = f.src.world().obstacle_distance(c.data());
        if (g.at(ix, iy, iz) == Cell::kFree) { EXPECT_GE(dist, 0.27 - 1e-9) << ix << " " << iy << " " << iz; }
        if (dist < 0.0) { EXPECT_EQ(g.at(ix, iy, iz), Cell::kOccupied); }
      }
}

TEST(Forest, GoalsOutsideOrInObstaclesAreRejected) {
  {
    Forest f;
    f.mission.goals[1] = {45, 23, 4};
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("world"), std::string::npos) << err;
    EXPECT_NE(err.find("goal G2 (45, 23, 4) is outside the map"), std::string::npos) << err;
    EXPECT_NE(err.find("margin"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
  }
  {
    Forest f;
    f.mission.goals[0] = {22.2, 38, 1.5};
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("goal G1 (22.2, 38, 1.5) lies in occupied cell"), std::string::npos) << err;
    EXPECT_NE(err.find("0.04 m from the nearest cylinder"), std::string::npos) << err;
  }
  {
    Forest f;
    f.mission.goals[2] = {22, 0, 9.0};  // above the map (8.6 m)
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("goal G3"), std::string::npos) << err;
  }
  {
    Forest f;
    f.mission.start_position = {2, 2, 0};
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("start position (2, 2, 0) lies in occupied cell"), std::string::npos) << err;
  }
  {  // 3d: landing below G4 would cross a horizontal bar
    Forest f;
    ASSERT_TRUE(set_param(f.decl, "mode", S("3d")));
    f.mission.goals[3] = {1, 24, 5};
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("the landing below goal G4 (1, 24) crosses occupied cell"), std::string::npos) << err;
    Forest g;  // without landing the same goal is fine
    ASSERT_TRUE(set_param(g.decl, "mode", S("3d")));
    g.mission.goals[3] = {1, 24, 5};
    g.land = false;
    EXPECT_TRUE(g.init(&err)) << err;
  }
  {  // 3d: a goal inside a bar's inflated cells
    Forest f;
    ASSERT_TRUE(set_param(f.decl, "mode", S("3d")));
    f.mission.goals[3] = {0, 24, 6.1};
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("goal G4"), std::string::npos) << err;
  }
}

TEST(Forest, BadParameters) {
  {
    Forest f;
    // The declaration rejects it before the plugin sees it...
    EXPECT_FALSE(set_param(f.decl, "resolution", V{1.0, 0.0, 0.2}));
    EXPECT_FALSE(set_param(f.decl, "resolution", V{1.0, 1.0}));
    EXPECT_FALSE(set_param(f.decl, "mode", S("4d")));
  }
  {
    // ...and the plugin's own validation too, if a member gets it anyway.
    Forest f;
    const mppi::ParamSpec* s = f.decl.find("resolution");
    ASSERT_NE(s, nullptr);
    s->assign(mppi::ParamValue(V{1.0, -1.0, 0.2}));
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("resolution[1] = -1 must be > 0"), std::string::npos) << err;
  }
  {
    Forest f;
    ASSERT_TRUE(set_param(f.decl, "inflation", 2.0));
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("closes the 4 m gaps"), std::string::npos) << err;
  }
  {
    Forest f;
    ASSERT_TRUE(set_param(f.decl, "resolution", V{1e-4, 1e-4, 1e-4}));
    std::string err;
    EXPECT_FALSE(f.init(&err));
    EXPECT_NE(err.find("larger than the limit"), std::string::npos) << err;
  }
}

TEST(Forest, RandomLayoutIsSeededAndKeepsGoalsFree) {
  auto build = [](int seed, const char* mode, std::vector<mppi::maps::Cylinder>* out) {
    Forest f;
    EXPECT_TRUE(set_param(f.decl, "layout", S("random")));
    EXPECT_TRUE(set_param(f.decl, "mode", S(mode)));
    EXPECT_TRUE(set_param(f.decl, "seed", std::int64_t{seed}));
    std::string err;
    EXPECT_TRUE(f.init(&err)) << err;
    *out = f.src.world().cylinders();
    for (const auto& goal : f.mission.goals) EXPECT_EQ(f.src.grid().at_point(goal.position[0], goal.position[1], goal.position[2]), Cell::kFree);
    // Landing column of the last goal is clear.
    for (double z = 0.1; z < 5.0; z += 0.2) EXPECT_EQ(f.src.grid().at_point(0, 22, z), Cell::kFree) << z;
    for (const auto& c : *out)
      if (c.axis == 2) { EXPECT_GE(std::hypot(c.a[0] - 23, c.a[1] - 38), 0.16 + 0.27 + 1.0 - 1e-9); }
  };
  std::vector<mppi::maps::Cylinder> a, b, c;
  build(3, "2d", &a);
  build(3, "2d", &b);
  build(4, "2d", &c);
  EXPECT_EQ(a.size(), 100u);  // 0.0625 / m^2 over 40 x 40 m
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].a, b[i].a);
  }
  ASSERT_EQ(c.size(), a.size());
  int same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i].a == c[i].a;
  EXPECT_LT(same, 5);
  // Separation between axes.
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      EXPECT_GE(std::hypot(a[i].a[0] - a[j].a[0], a[i].a[1] - a[j].a[1]), 2.0 - 1e-12);
  std::vector<mppi::maps::Cylinder> d;
  build(5, "3d", &d);
  int bars = 0;
  for (const auto& cy : d) bars += cy.axis != 2;
  EXPECT_GT(bars, 0);
}
