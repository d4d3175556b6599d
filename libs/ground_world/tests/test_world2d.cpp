// World2D queries against closed forms: distance, ray cast, footprints, walls.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mppi/ground_world/world2d.hpp"

namespace gw = mppi::ground_world;
using gw::Vec2;
using gw::World2D;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

World2D sample_world() {
  World2D w;
  std::string err;
  EXPECT_EQ(w.add_circle({{5, 0}, 1}, &err), 0) << err;
  EXPECT_EQ(w.add_box({{0, 5}, {2, 1}, 0}, &err), 1) << err;  // [-1, 1] x [4.5, 5.5]
  EXPECT_EQ(w.add_polygon({{-6, -1}, {-4, -1}, {-5, 1}}, &err), 2) << err;
  return w;
}
}  // namespace

TEST(GroundWorldWorld, RejectsBadShapes) {
  World2D w;
  std::string err;
  EXPECT_EQ(w.add_circle({{0, 0}, -1}, &err), World2D::kNone);
  EXPECT_NE(err.find("radius must be > 0"), std::string::npos) << err;
  EXPECT_EQ(w.add_circle({{0, kInf}, 1}, &err), World2D::kNone);
  EXPECT_NE(err.find("finite"), std::string::npos) << err;
  EXPECT_EQ(w.add_box({{0, 0}, {0, 1}, 0}, &err), World2D::kNone);
  EXPECT_EQ(w.add_polygon({{0, 0}, {2, 2}, {2, 0}, {0, 2}}, &err), World2D::kNone);
  EXPECT_NE(err.find("not simple"), std::string::npos) << err;
  EXPECT_FALSE(w.set_bounds({0, 0, -1, 1}, gw::Outside::kWall, &err));
  EXPECT_EQ(w.size(), 0u);
}

TEST(GroundWorldWorld, SignedDistanceClosedForm) {
  const World2D w = sample_world();
  // Between the circle and the box: from (2, 2) the circle is at sqrt(9+4)-1,
  // the box bottom edge (y = 4.5) at 2.5 -> circle.
  auto n = w.nearest({2, 2});
  EXPECT_EQ(n.obstacle, 0);
  EXPECT_NEAR(n.distance, std::sqrt(13.0) - 1.0, 1e-12);
  n = w.nearest({0, 4});
  EXPECT_EQ(n.obstacle, 1);
  EXPECT_NEAR(n.distance, 0.5, 1e-12);
  // Inside the box: 0.25 from its top edge.
  n = w.nearest({0.3, 5.25});
  EXPECT_EQ(n.obstacle, 1);
  EXPECT_NEAR(n.distance, -0.25, 1e-12);
  // Inside the circle.
  n = w.nearest({5.5, 0});
  EXPECT_EQ(n.obstacle, 0);
  EXPECT_NEAR(n.distance, -0.5, 1e-12);
  // Near the triangle's apex (-5, 1): straight above it.
  n = w.nearest({-5, 3});
  EXPECT_EQ(n.obstacle, 2);
  EXPECT_NEAR(n.distance, 2.0, 1e-12);
  EXPECT_TRUE(w.inside({-5, 0}));
  EXPECT_FALSE(w.inside({-5, 1.01}));
  EXPECT_TRUE(w.inside({4, 0}));  // on the circle
  // As a WorldGeometry (z ignored).
  const double p[3] = {2, 2, 7};
  EXPECT_NEAR(w.distance(p), std::sqrt(13.0) - 1.0, 1e-12);
  const mppi::WorldGeometry& geo = w;
  EXPECT_TRUE(geo.collides(p, 2.7));
  EXPECT_FALSE(geo.collides(p, 2.5));
  // Empty world.
  World2D empty;
  EXPECT_EQ(empty.nearest({0, 0}).obstacle, World2D::kNone);
  EXPECT_EQ(empty.nearest({0, 0}).distance, kInf);
}

TEST(GroundWorldWorld, RayCastHitsFirstObstacle) {
  const World2D w = sample_world();
  auto h = w.ray_cast({0, 0}, 0.0, 100.0);
  EXPECT_EQ(h.obstacle, 0);
  EXPECT_NEAR(h.distance, 4.0, 1e-12);
  h = w.ray_cast({0, 0}, M_PI / 2, 100.0);
  EXPECT_EQ(h.obstacle, 1);
  EXPECT_NEAR(h.distance, 4.5, 1e-12);
  h = w.ray_cast({0, 0}, M_PI, 100.0);  // the triangle's vertical... its edges at y = 0
  EXPECT_EQ(h.obstacle, 2);
  // Edge (-4,-1)-(-5,1) at y = 0: x = -4.5.
  EXPECT_NEAR(h.distance, 4.5, 1e-12);
  h = w.ray_cast({0, 0}, -M_PI / 2, 100.0);
  EXPECT_EQ(h.obstacle, World2D::kNone);
  EXPECT_EQ(h.distance, kInf);
  // Out of range.
  h = w.ray_cast({0, 0}, 0.0, 3.9);
  EXPECT_EQ(h.obstacle, World2D::kNone);
  // Exactly at range counts.
  h = w.ray_cast({0, 0}, 0.0, 4.0);
  EXPECT_EQ(h.obstacle, 0);
  // Diagonal into the box corner region: from (3, 3) towards (0, 5): the box's right edge x = 1
  // is reached at y = 3 + 2 * (2/3) = 4.33 < 4.5 (below the box), so it enters through y = 4.5
  // at x = 3 - 1.5 * 1.5 = 0.75.
  const Vec2 o{3, 3};
  const double dx = -3, dy = 2, len = std::hypot(dx, dy);
  h = w.ray_cast(o, Vec2{dx / len, dy / len}, 100.0);
  EXPECT_EQ(h.obstacle, 1);
  EXPECT_NEAR(h.distance, std::hypot(3 - 0.75, 1.5), 1e-12);
  // Origin inside an obstacle.
  h = w.ray_cast({5, 0.2}, 1.0, 10.0);
  EXPECT_EQ(h.obstacle, 0);
  EXPECT_EQ(h.distance, 0.0);
}

TEST(GroundWorldWorld, WallBoundsAndFreeBounds) {
  World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({-10, -5, 10, 5}, gw::Outside::kWall, &err)) << err;
  auto n = w.nearest({0, 0});
  EXPECT_EQ(n.obstacle, World2D::kWall);
  EXPECT_DOUBLE_EQ(n.distance, 5.0);
  n = w.nearest({12, 0});
  EXPECT_DOUBLE_EQ(n.distance, -2.0);
  EXPECT_TRUE(w.inside({12, 0}));
  auto h = w.ray_cast({0, 0}, 0.0, 100.0);
  EXPECT_EQ(h.obstacle, World2D::kWall);
  EXPECT_DOUBLE_EQ(h.distance, 10.0);
  h = w.ray_cast({0, 0}, M_PI / 4, 100.0);
  EXPECT_NEAR(h.distance, 5.0 * std::sqrt(2.0), 1e-12);
  h = w.ray_cast({0, 0}, 0.0, 9.0);
  EXPECT_EQ(h.obstacle, World2D::kNone);
  EXPECT_TRUE(w.collides(gw::Footprint::circle(0.5), {9.6, 0, 0}));
  EXPECT_FALSE(w.collides(gw::Footprint::circle(0.5), {9.4, 0, 0}));
  EXPECT_NEAR(w.clearance(gw::Footprint::circle(0.5), {9.4, 0, 0}).distance, 0.1, 1e-12);

  ASSERT_TRUE(w.set_bounds({-10, -5, 10, 5}, gw::Outside::kFree, &err));
  EXPECT_EQ(w.nearest({0, 0}).obstacle, World2D::kNone);
  EXPECT_FALSE(w.inside({12, 0}));
  EXPECT_EQ(w.ray_cast({0, 0}, 0.0, 100.0).obstacle, World2D::kNone);
  const auto b = w.bounds();
  EXPECT_EQ(b[0], -10);
  EXPECT_EQ(b[4], 5);
}

TEST(GroundWorldWorld, CircleFootprintClearance) {
  const World2D w = sample_world();
  const auto fp = gw::Footprint::circle(0.5);
  auto c = w.clearance(fp, {2, 0, 0});
  EXPECT_EQ(c.obstacle, 0);
  EXPECT_NEAR(c.distance, 1.5, 1e-12);
  EXPECT_FALSE(w.collides(fp, {2, 0, 0}));
  c = w.clearance(fp, {3.7, 0, 0});
  EXPECT_NEAR(c.distance, -0.2, 1e-12);
  EXPECT_TRUE(w.collides(fp, {3.7, 0, 0}));
  EXPECT_TRUE(w.collides(fp, {3.5, 0, 0}));  // touching counts
  EXPECT_NEAR(w.obstacle_clearance(1, fp, {0, 3, 0}), 1.0, 1e-12);
}

TEST(GroundWorldWorld, PolygonFootprintClearance) {
  const World2D w = sample_world();
  gw::Footprint fp;
  std::string err;
  // A 1 m x 0.6 m rectangle about the robot's origin.
  ASSERT_TRUE(gw::Footprint::polygon({{-0.5, -0.3}, {0.5, -0.3}, {0.5, 0.3}, {-0.5, 0.3}}, &fp, &err)) << err;
  EXPECT_NEAR(fp.radius(), std::hypot(0.5, 0.3), 1e-15);
  // Facing the circle: front edge at x = 3, circle surface at 4.
  auto c = w.clearance(fp, {2.5, 0, 0});
  EXPECT_EQ(c.obstacle, 0);
  EXPECT_NEAR(c.distance, 1.0, 1e-12);
  // Turned a quarter: the front is now 0.3 from the centre.
  c = w.clearance(fp, {2.5, 0, M_PI / 2});
  EXPECT_NEAR(c.distance, 4.0 - 2.8, 1e-12);
  // Below the box (bottom at 4.5): top edge at 4.3.
  c = w.clearance(fp, {0, 4.0, 0});
  EXPECT_EQ(c.obstacle, 1);
  EXPECT_NEAR(c.distance, 0.2, 1e-12);
  // Corner to corner: footprint corner (2 - 0.5, 3.2 + 0.3) = (1.5, 3.5) vs box corner (1, 4.5).
  c = w.clearance(fp, {2.0, 3.2, 0});
  EXPECT_EQ(c.obstacle, 1);
  EXPECT_NEAR(c.distance, std::hypot(0.5, 1.0), 1e-12);
  // Overlap: the footprint's top corners 0.2 inside the box.
  c = w.clearance(fp, {0, 4.4, 0});
  EXPECT_TRUE(w.collides(fp, {0, 4.4, 0}));
  EXPECT_NEAR(c.distance, -0.2, 1e-12);
  // Crossing without a vertex inside the other: a long thin footprint through the box.
  gw::Footprint bar;
  ASSERT_TRUE(gw::Footprint::polygon({{-3, -0.05}, {3, -0.05}, {3, 0.05}, {-3, 0.05}}, &bar, &err));
  EXPECT_TRUE(w.collides(bar, {0, 5, 0}));
  EXPECT_LE(w.clearance(bar, {0, 5, 0}).distance, 0.0);
  // A circle obstacle inside a big footprint.
  gw::Footprint big;
  ASSERT_TRUE(gw::Footprint::polygon({{-3, -3}, {3, -3}, {3, 3}, {-3, 3}}, &big, &err));
  EXPECT_TRUE(w.collides(big, {5, 0, 0}));
  EXPECT_NEAR(w.obstacle_clearance(0, big, {5, 0, 0}), -4.0, 1e-12);  // centre 3 deep, plus radius
  // Bad footprints.
  EXPECT_FALSE(gw::Footprint::polygon({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, &fp, &err));
  EXPECT_NE(err.find("not a simple polygon"), std::string::npos) << err;
}

TEST(GroundWorldWorld, PolygonFootprintAgainstWall) {
  World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({0, 0, 10, 10}, gw::Outside::kWall, &err));
  gw::Footprint fp;
  ASSERT_TRUE(gw::Footprint::polygon({{-0.5, -0.3}, {0.5, -0.3}, {0.5, 0.3}, {-0.5, 0.3}}, &fp, &err));
  auto c = w.clearance(fp, {5, 1, 0});
  EXPECT_EQ(c.obstacle, World2D::kWall);
  EXPECT_NEAR(c.distance, 0.7, 1e-12);
  c = w.clearance(fp, {5, 1, M_PI / 2});
  EXPECT_NEAR(c.distance, 0.5, 1e-12);
  c = w.clearance(fp, {9.7, 5, 0});
  EXPECT_NEAR(c.distance, -0.2, 1e-12);
  EXPECT_TRUE(w.collides(fp, {9.7, 5, 0}));
}

TEST(GroundWorldWorld, PrimitivesListEveryObstacle) {
  World2D w = sample_world();
  std::string err;
  ASSERT_TRUE(w.set_bounds({-10, -10, 10, 10}, gw::Outside::kWall, &err));
  const auto p = w.primitives();
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0], "circle 5 0 1");
  EXPECT_EQ(p[1], "box 0 5 2 1 0");
  EXPECT_EQ(p[2].rfind("polygon 3 ", 0), 0u);
  EXPECT_EQ(p[3], "bounds -10 -10 10 10 wall");
}

namespace {
/// A cluttered world: trees, rotated boxes and an L-shaped polygon, walled.
World2D cluttered() {
  World2D w;
  std::string err;
  EXPECT_TRUE(w.set_bounds({-10, -10, 10, 10}, gw::Outside::kWall, &err));
  std::uint64_t s = 12345;
  auto next = [&s]() {  // a fixed LCG, enough for test positions
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) / 9007199254740992.0;
  };
  for (int i = 0; i < 25; ++i) w.add_circle({{-9 + 18 * next(), -9 + 18 * next()}, 0.2 + 0.5 * next()}, &err);
  for (int i = 0; i < 8; ++i)
    w.add_box({{-9 + 18 * next(), -9 + 18 * next()}, {0.3 + 2 * next(), 0.3 + next()}, 6.28 * next()}, &err);
  w.add_polygon({{2, 2}, {5, 2}, {5, 3}, {3, 3}, {3, 6}, {2, 6}}, &err);
  return w;
}
}  // namespace

TEST(GroundWorldWorld, RayHitsLieOnSurfacesAndRaysBeforeThemAreFree) {
  const World2D w = cluttered();
  int hits = 0;
  for (int k = 0; k < 400; ++k) {
    const Vec2 o{-8 + 16 * ((k * 37) % 101) / 100.0, -8 + 16 * ((k * 53) % 97) / 96.0};
    if (w.inside(o)) continue;
    const double a = k * 0.7853981 + 0.1 * k;
    const Vec2 d{std::cos(a), std::sin(a)};
    const auto h = w.ray_cast(o, d, 50.0);
    ASSERT_NE(h.obstacle, World2D::kNone);  // walled: every ray ends somewhere
    ++hits;
    const Vec2 p{o.x + h.distance * d.x, o.y + h.distance * d.y};
    EXPECT_NEAR(w.obstacle_distance(h.obstacle, p), 0.0, 1e-9) << k;
    for (int j = 0; j < 50; ++j) {
      const double t = h.distance * j / 50.0;
      EXPECT_GT(w.signed_distance({o.x + t * d.x, o.y + t * d.y}), -1e-9) << k << " " << j;
    }
  }
  EXPECT_GT(hits, 200);
}

TEST(GroundWorldWorld, PolygonFootprintClearanceMatchesBoundarySampling) {
  // Away from obstacles, the clearance of a polygon is the least signed
  // distance over its boundary: sampled every 1 mm it is within 1 mm above.
  const World2D w = cluttered();
  gw::Footprint fp;
  std::string err;
  ASSERT_TRUE(gw::Footprint::polygon({{-0.6, -0.4}, {0.6, -0.4}, {0.8, 0}, {0.6, 0.4}, {-0.6, 0.4}}, &fp, &err));
  int free_poses = 0, colliding = 0;
  for (int k = 0; k < 150; ++k) {
    const gw::Pose2 pose{-8 + 16 * ((k * 41) % 89) / 88.0, -8 + 16 * ((k * 29) % 83) / 82.0, 0.37 * k};
    const auto c = w.clearance(fp, pose);
    const auto& v = fp.vertices();
    double sampled = std::numeric_limits<double>::infinity();
    bool any_inside = false;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Vec2 a = gw::transform(pose, v[i]), b = gw::transform(pose, v[(i + 1) % v.size()]);
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const int n = static_cast<int>(len / 0.001) + 1;
      for (int j = 0; j <= n; ++j) {
        const Vec2 p{a.x + (b.x - a.x) * j / n, a.y + (b.y - a.y) * j / n};
        const double d = w.signed_distance(p);
        sampled = std::min(sampled, d);
        any_inside = any_inside || d <= 0.0;
      }
    }
    if (c.distance > 0.0) {
      ++free_poses;
      EXPECT_FALSE(any_inside) << k;
      EXPECT_LE(c.distance, sampled + 1e-12) << k;
      EXPECT_GE(c.distance, sampled - 0.001) << k;
      EXPECT_FALSE(w.collides(fp, pose));
    } else {
      ++colliding;
      EXPECT_TRUE(w.collides(fp, pose));
    }
  }
  EXPECT_GT(free_poses, 30);
  EXPECT_GT(colliding, 10);
}

TEST(GroundWorldWorld, IndexGivesTheSameAnswersAsTheFullScan) {
  const World2D plain = cluttered();
  ASSERT_FALSE(plain.has_index());
  for (double cell : {0.0, 0.3, 4.0}) {
    World2D indexed = cluttered();
    indexed.build_index(cell);
    ASSERT_TRUE(indexed.has_index());
    gw::Footprint box;
    std::string err;
    ASSERT_TRUE(gw::Footprint::polygon({{-0.5, -0.3}, {0.5, -0.3}, {0.5, 0.3}, {-0.5, 0.3}}, &box, &err));
    const auto disc = gw::Footprint::circle(0.4);
    for (int k = 0; k < 600; ++k) {
      // Queries inside and well outside the obstacles' extent.
      const Vec2 p{-14 + 28 * ((k * 37) % 211) / 210.0, -14 + 28 * ((k * 53) % 199) / 198.0};
      const gw::Pose2 pose{p.x, p.y, 0.21 * k};
      const auto a = plain.nearest(p), b = indexed.nearest(p);
      EXPECT_EQ(a.distance, b.distance) << k;
      EXPECT_EQ(a.obstacle, b.obstacle) << k;
      EXPECT_EQ(plain.inside(p), indexed.inside(p)) << k;
      const auto ra = plain.ray_cast(p, 0.77 * k, 12.0), rb = indexed.ray_cast(p, 0.77 * k, 12.0);
      EXPECT_EQ(ra.distance, rb.distance) << k;
      EXPECT_EQ(ra.obstacle, rb.obstacle) << k;
      const gw::Footprint* fps[] = {&box, &disc};
      for (const gw::Footprint* fp : fps) {
        const auto ca = plain.clearance(*fp, pose), cb = indexed.clearance(*fp, pose);
        EXPECT_EQ(ca.distance, cb.distance) << k;
        EXPECT_EQ(ca.obstacle, cb.obstacle) << k;
      }
    }
    // Adding an obstacle drops the index (answers stay right).
    indexed.add_circle({{0, 0}, 0.1}, &err);
    EXPECT_FALSE(indexed.has_index());
  }
  // Without bounds, far away: the window grows until it covers everything.
  World2D open = cluttered();
  open.clear_bounds();
  World2D open_indexed = open;
  open_indexed.build_index();
  const auto a = open.nearest({100, -80}), b = open_indexed.nearest({100, -80});
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.obstacle, b.obstacle);
  EXPECT_GT(a.distance, 100.0);
}

TEST(GroundWorldWorld, NonFiniteQueriesAreNaNAndCollide) {
  World2D w = cluttered();
  w.build_index();
  const double nan = std::nan("");
  EXPECT_TRUE(std::isnan(w.nearest({nan, 0}).distance));
  EXPECT_EQ(w.nearest({0, kInf}).obstacle, World2D::kNone);
  EXPECT_FALSE(w.inside({nan, nan}));
  EXPECT_TRUE(std::isnan(w.ray_cast({0, nan}, 0.0, 10.0).distance));
  EXPECT_TRUE(std::isnan(w.ray_cast({0, 0}, nan, 10.0).distance));
  EXPECT_TRUE(w.collides(gw::Footprint::circle(0.1), {nan, 0, 0}));
  EXPECT_TRUE(std::isnan(w.clearance(gw::Footprint::circle(0.1), {0, 0, kInf}).distance));
  // Huge but finite: exact answers, no overflow in the index.
  EXPECT_LT(w.nearest({1e300, -1e300}).distance, -1e299);  // deep in the wall
  World2D open = w;
  open.clear_bounds();
  EXPECT_GT(open.nearest({1e300, -1e300}).distance, 1e299);
  EXPECT_EQ(open.ray_cast({1e200, 0}, 0.0, 10.0).obstacle, World2D::kNone);
  EXPECT_EQ(w.ray_cast({1e200, 0}, 0.0, 10.0).obstacle, World2D::kWall);  // outside the walled bounds
}
