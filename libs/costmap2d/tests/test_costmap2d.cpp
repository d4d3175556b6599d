// Costmap2D geometry, conversions, change tracking and the lookup view.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/costmap2d/device_costmap.hpp"

using namespace mppi::costmap2d;

namespace {
CostmapGeometry geom(int nx, int ny, double res, double ox, double oy) {
  CostmapGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.resolution = res;
  g.origin_x = ox;
  g.origin_y = oy;
  return g;
}
}  // namespace

TEST(Costmap2D, ValuesHaveNav2Meaning) {
  EXPECT_EQ(FREE_SPACE, 0);
  EXPECT_EQ(INSCRIBED_INFLATED_OBSTACLE, 253);
  EXPECT_EQ(LETHAL_OBSTACLE, 254);
  EXPECT_EQ(NO_INFORMATION, 255);
}

TEST(Costmap2D, GeometryValidation) {
  std::string err;
  EXPECT_TRUE(geom(10, 5, 0.05, -1, 2).IsValid(&err));
  EXPECT_FALSE(geom(0, 5, 0.05, 0, 0).IsValid(&err));
  EXPECT_NE(err.find("0 x 5"), std::string::npos) << err;
  EXPECT_FALSE(geom(5, 5, 0.0, 0, 0).IsValid(&err));
  EXPECT_NE(err.find("resolution"), std::string::npos) << err;
  EXPECT_FALSE(geom(5, 5, 0.1, std::nan(""), 0).IsValid(&err));
  EXPECT_NE(err.find("origin"), std::string::npos) << err;
  EXPECT_FALSE(geom(1 << 15, 1 << 14, 0.1, 0, 0).IsValid(&err));
  EXPECT_THROW(Costmap2D(geom(-1, 2, 1, 0, 0), 0), std::invalid_argument);
}

TEST(Costmap2D, WorldMapConversions) {
  Costmap2D m(geom(10, 4, 0.5, -1.0, 2.0), FREE_SPACE);
  int ix = -7, iy = -7;
  ASSERT_TRUE(m.world_to_map(-1.0, 2.0, &ix, &iy));
  EXPECT_EQ(ix, 0);
  EXPECT_EQ(iy, 0);
  ASSERT_TRUE(m.world_to_map(3.99, 3.99, &ix, &iy));
  EXPECT_EQ(ix, 9);
  EXPECT_EQ(iy, 3);
  ASSERT_TRUE(m.world_to_map(0.26, 2.74, &ix, &iy));
  EXPECT_EQ(ix, 2);
  EXPECT_EQ(iy, 1);
  ix = iy = -7;
  EXPECT_FALSE(m.world_to_map(4.0, 2.5, &ix, &iy));  // max edge is outside
  EXPECT_FALSE(m.world_to_map(-1.01, 2.5, &ix, &iy));
  EXPECT_FALSE(m.world_to_map(0.0, 4.0, &ix, &iy));
  EXPECT_FALSE(m.world_to_map(std::nan(""), 2.5, &ix, &iy));
  EXPECT_FALSE(m.world_to_map(std::numeric_limits<double>::infinity(), 2.5, &ix, &iy));
  EXPECT_EQ(ix, -7);
  double wx, wy;
  m.map_to_world(2, 1, &wx, &wy);
  EXPECT_DOUBLE_EQ(wx, 0.25);
  EXPECT_DOUBLE_EQ(wy, 2.75);
  // Round trip of every centre.
  for (int y = 0; y < m.ny(); ++y)
    for (int x = 0; x < m.nx(); ++x) {
      m.map_to_world(x, y, &wx, &wy);
      ASSERT_TRUE(m.world_to_map(wx, wy, &ix, &iy));
      EXPECT_EQ(ix, x);
      EXPECT_EQ(iy, y);
    }
  m.world_to_map_unbounded(-2.0, 1.0, &ix, &iy);
  EXPECT_EQ(ix, -2);
  EXPECT_EQ(iy, -2);
}

TEST(Costmap2D, OutsideValueAndAccess) {
  Costmap2D m(geom(3, 3, 1.0, 0, 0), FREE_SPACE);
  EXPECT_EQ(m.outside(), LETHAL_OBSTACLE);
  EXPECT_EQ(m.at(-1, 0), LETHAL_OBSTACLE);
  EXPECT_EQ(m.at_world(5.0, 0.5), LETHAL_OBSTACLE);
  m.set_outside(NO_INFORMATION);
  EXPECT_EQ(m.at(3, 0), NO_INFORMATION);
  m.set(1, 2, 77);
  EXPECT_EQ(m.at(1, 2), 77);
  EXPECT_EQ(m.data()[m.index(1, 2)], 77);
  EXPECT_EQ(m.at_world(1.5, 2.5), 77);
  m.set(9, 9, 5);  // ignored
  EXPECT_EQ(m.count(FREE_SPACE), 8u);
}

TEST(Costmap2D, ChangeTrackingRecordsWindowsWithoutAllocating) {
  Costmap2D m(geom(100, 80, 0.1, 0, 0), FREE_SPACE);
  EXPECT_TRUE(m.all_dirty());
  EXPECT_EQ(m.dirty_bounds(), m.full_window());
  m.clear_changes();
  EXPECT_FALSE(m.all_dirty());
  EXPECT_TRUE(m.dirty_windows().empty());
  const auto v0 = m.version();
  m.set(5, 5, FREE_SPACE);  // no change: nothing recorded
  EXPECT_TRUE(m.dirty_windows().empty());
  EXPECT_EQ(m.version(), v0);
  m.set(5, 5, 10);
  m.set(6, 5, 10);  // neighbour merges into one window
  ASSERT_EQ(m.dirty_windows().size(), 1u);
  EXPECT_EQ(m.dirty_windows()[0], (Window{5, 5, 7, 6}));
  m.set(90, 70, 3);
  ASSERT_EQ(m.dirty_windows().size(), 2u);
  EXPECT_GT(m.version(), v0);
  // Many scattered changes: the list stays within its reserved capacity and
  // its windows still cover every changed cell.
  const std::size_t cap = m.dirty_windows().capacity();
  const std::uint8_t* cells = m.data();
  EXPECT_GE(cap, Costmap2D::kMaxDirtyWindows);
  std::mt19937 rng(3);
  std::vector<std::pair<int, int>> changed;
  for (int i = 0; i < 1000; ++i) {
    const int x = static_cast<int>(rng() % 100), y = static_cast<int>(rng() % 80);
    if (m.at(x, y) == 200) continue;
    m.set(x, y, 200);
    changed.push_back({x, y});
  }
  EXPECT_EQ(m.dirty_windows().capacity(), cap);
  EXPECT_LE(m.dirty_windows().size(), Costmap2D::kMaxDirtyWindows);
  EXPECT_EQ(m.data(), cells);
  for (auto [x, y] : changed) {
    bool covered = false;
    for (const Window& w : m.dirty_windows())
      covered |= x >= w.x0 && x < w.x1 && y >= w.y0 && y < w.y1;
    EXPECT_TRUE(covered) << x << "," << y;
  }
  m.clear_changes();
  m.fill({-5, -5, 3, 2}, 9);  // clipped
  ASSERT_EQ(m.dirty_windows().size(), 1u);
  EXPECT_EQ(m.dirty_windows()[0], (Window{0, 0, 3, 2}));
  EXPECT_EQ(m.at(2, 1), 9);
  EXPECT_NE(m.at(3, 1), 9);
}

TEST(Costmap2D, CopyFromRecordsOnlyDifferences) {
  Costmap2D a(geom(20, 10, 0.1, 0, 0), FREE_SPACE), b(geom(20, 10, 0.1, 0, 0), FREE_SPACE);
  b.set(3, 4, 50);
  b.set(15, 4, 60);
  b.set(7, 8, 70);
  a.clear_changes();
  a.copy_from(b);
  EXPECT_FALSE(a.all_dirty());
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) EXPECT_EQ(a.at(x, y), b.at(x, y));
  EXPECT_EQ(a.dirty_bounds(), (Window{3, 4, 16, 9}));
  Costmap2D c;
  c.copy_from(b);  // other geometry: everything dirty
  EXPECT_TRUE(c.all_dirty());
  EXPECT_EQ(c.geometry(), b.geometry());
  EXPECT_EQ(c.at(7, 8), 70);
}

TEST(Costmap2D, ViewLookupMatchesTheMap) {
  Costmap2D m(geom(7, 5, 0.25, -0.5, 1.0), FREE_SPACE);
  std::mt19937 rng(11);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) m.set(x, y, static_cast<std::uint8_t>(rng() % 256));
  m.set_outside(NO_INFORMATION);
  const DeviceCostmapView v = m.view();
  EXPECT_EQ(v.cells, m.data());
  std::uniform_real_distribution<double> ux(-1.0, 1.6), uy(0.5, 2.6);
  for (int i = 0; i < 2000; ++i) {
    const float x = static_cast<float>(ux(rng)), y = static_cast<float>(uy(rng));
    EXPECT_EQ(cost_at(v, x, y), m.at_world(x, y)) << x << "," << y;
  }
  EXPECT_EQ(cost_at(v, std::nanf(""), 1.5f), NO_INFORMATION);
  EXPECT_EQ(cost_at(v, 1e30f, 1.5f), NO_INFORMATION);
  // Bilinear: the value at a centre is the cell's; between two centres the mean.
  double cx, cy;
  m.map_to_world(2, 3, &cx, &cy);
  EXPECT_FLOAT_EQ(cost_bilinear(v, static_cast<float>(cx), static_cast<float>(cy)), m.at(2, 3));
  const float mid = cost_bilinear(v, static_cast<float>(cx + 0.125), static_cast<float>(cy));
  EXPECT_NEAR(mid, 0.5f * (m.at(2, 3) + m.at(3, 3)), 1e-3f);
  const float quad = cost_bilinear(v, static_cast<float>(cx + 0.125), static_cast<float>(cy + 0.125));
  EXPECT_NEAR(quad, 0.25f * (m.at(2, 3) + m.at(3, 3) + m.at(2, 4) + m.at(3, 4)), 1e-3f);
  // Half a cell beyond the last centre mixes in the outside value.
  m.map_to_world(6, 0, &cx, &cy);
  EXPECT_NEAR(cost_bilinear(v, static_cast<float>(cx + 0.125), static_cast<float>(cy)),
              0.5f * (m.at(6, 0) + 255), 1e-3f);
  EXPECT_FLOAT_EQ(cost_bilinear(v, 100.f, 1.f), 255.f);
}
