// The simulated LiDAR on a known world, its validation, noise reproducibility, and the mapper.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include "mppi/ground_world/lidar.hpp"
#include "mppi/ground_world/rasterize.hpp"

// Counts every allocation of this test binary (scan and integrate must make none).
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace gw = mppi::ground_world;
using mppi::Cell;

namespace {
constexpr float kInfF = std::numeric_limits<float>::infinity();

gw::Lidar2D make(const gw::LidarParams& p) {
  gw::Lidar2D l;
  std::string err;
  EXPECT_TRUE(l.configure(p, &err)) << err;
  return l;
}
}  // namespace

TEST(GroundWorldLidar, ValidationIsOneLineWithTheFix) {
  gw::Lidar2D l;
  std::string err;
  gw::LidarParams p;
  p.beams = 0;
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_EQ(err, "lidar beams: must be >= 1, got 0; e.g. 360");
  p = {};
  p.fov = 0;
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_EQ(err.rfind("lidar fov: must be in (0, 2 pi] [rad], got 0; give radians", 0), 0u) << err;
  p.fov = 360;  // degrees by mistake
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_NE(err.find("got 360"), std::string::npos) << err;
  p = {};
  p.max_range = 0;
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_EQ(err, "lidar max_range: must be > 0 [m], got 0; e.g. 10");
  p = {};
  p.min_range = 20;
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_NE(err.find("lidar min_range: must be >= 0 and < max_range"), std::string::npos) << err;
  p = {};
  p.noise_stddev = -0.1;
  EXPECT_FALSE(l.configure(p, &err));
  EXPECT_FALSE(l.configured());
  for (const char c : err) EXPECT_NE(c, '\n');
}

TEST(GroundWorldLidar, BeamAngles) {
  gw::LidarParams p;
  p.beams = 4;
  auto l = make(p);  // full circle: no repeated beam
  EXPECT_DOUBLE_EQ(l.angle_min(), -M_PI);
  EXPECT_DOUBLE_EQ(l.angle_increment(), M_PI / 2);
  p.fov = M_PI;
  p.beams = 5;
  l = make(p);  // half circle, end to end
  EXPECT_DOUBLE_EQ(l.beam_angle(0), -M_PI / 2);
  EXPECT_DOUBLE_EQ(l.beam_angle(4), M_PI / 2);
}

TEST(GroundWorldLidar, RangesOnAKnownWorld) {
  // A 10 m x 6 m walled room with a post of radius 0.5 at (3, 0).
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({-5, -3, 5, 3}, gw::Outside::kWall, &err));
  ASSERT_EQ(w.add_circle({{3, 0}, 0.5}, &err), 0);
  gw::LidarParams p;
  p.beams = 8;  // every 45 degrees from -180
  p.max_range = 20;
  p.min_range = 0.1;
  p.mount = {0.5, 0, 0};  // half a metre ahead of the robot's origin
  auto l = make(p);
  const float* r = l.scan(w, {-0.5, 0, 0});  // sensor at the origin
  // beam 4 (0 rad): post at 2.5; beam 6 (+90): wall at 3; beam 0 (180): wall at 5;
  // beam 2 (-90): wall at 3; beam 5 (+45): the corner-ish wall y = 3 at 3 sqrt 2.
  EXPECT_NEAR(r[4], 2.5f, 1e-6);
  EXPECT_EQ(l.hit_ids()[4], 0);
  EXPECT_NEAR(r[6], 3.0f, 1e-6);
  EXPECT_EQ(l.hit_ids()[6], gw::World2D::kWall);
  EXPECT_NEAR(r[0], 5.0f, 1e-6);
  EXPECT_NEAR(r[2], 3.0f, 1e-6);
  EXPECT_NEAR(r[5], static_cast<float>(3 * std::sqrt(2.0)), 1e-5);
  // Rotated robot: the mount turns with it. Robot at (0, -0.5) facing +y puts the sensor at the origin.
  r = l.scan(w, {0, -0.5, M_PI / 2});
  EXPECT_NEAR(r[4], 3.0f, 1e-6);  // forward = +y: wall
  EXPECT_NEAR(r[2], 2.5f, 1e-6);  // sensor's right (-90) = world +x: post
  // Out of range and too close.
  p.max_range = 2.0;
  l = make(p);
  r = l.scan(w, {-0.5, 0, 0});
  EXPECT_EQ(r[4], kInfF);
  EXPECT_EQ(l.hit_ids()[4], gw::World2D::kNone);
  p.max_range = 20;
  p.min_range = 3.5;
  l = make(p);
  r = l.scan(w, {-0.5, 0, 0});
  EXPECT_EQ(r[4], -kInfF);
  EXPECT_NEAR(r[0], 5.0f, 1e-6);
}

TEST(GroundWorldLidar, NoiseIsSeededAndCounterBased) {
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({-5, -5, 5, 5}, gw::Outside::kWall, &err));
  gw::LidarParams p;
  p.beams = 720;
  p.max_range = 30;
  p.noise_stddev = 0.02;
  p.seed = 42;
  auto a = make(p), b = make(p);
  const std::vector<float> a0(a.scan(w, {}, 0), a.scan(w, {}, 0) + 720);
  const std::vector<float> a7(a.scan(w, {}, 7), a.scan(w, {}, 7) + 720);
  const std::vector<float> b7(b.scan(w, {}, 7), b.scan(w, {}, 7) + 720);
  EXPECT_EQ(a7, b7);   // same seed and scan index, whatever came before
  EXPECT_NE(a0, a7);   // another scan, other noise
  // The residual against the exact range is zero-mean with the given spread.
  gw::LidarParams exact = p;
  exact.noise_stddev = 0;
  auto e = make(exact);
  const float* r = e.scan(w, {});
  double s = 0, s2 = 0;
  for (int i = 0; i < 720; ++i) {
    const double d = a7[i] - r[i];
    s += d;
    s2 += d * d;
  }
  EXPECT_NEAR(s / 720, 0.0, 0.004);
  EXPECT_NEAR(std::sqrt(s2 / 720), 0.02, 0.003);
  // Internal counter: scan(w, pose) is scan number 0, 1, 2...
  auto c = make(p);
  c.scan(w, {});
  const std::vector<float> c1(c.scan(w, {}), c.ranges().data() + 720);
  const std::vector<float> a1(a.scan(w, {}, 1), a.scan(w, {}, 1) + 720);
  EXPECT_EQ(c1, a1);
}

TEST(GroundWorldLidar, MapperMarksFreeAndOccupied) {
  // A wall along x = 5 (a box x in [5, 6], y in [-5, 5]) and a 1 m grid from (-1, -5).
  gw::World2D w;
  std::string err;
  ASSERT_GE(w.add_box({{5.5, 0}, {1, 10}, 0}, &err), 0);
  gw::LidarParams p;
  p.beams = 1;  // one beam straight ahead
  p.fov = 0.1;
  p.max_range = 20;
  auto l = make(p);
  mppi::GridGeometry g;
  ASSERT_TRUE(gw::grid_geometry_for({-1, -5, 9, 5}, 1.0, &g, &err));
  mppi::VoxelGrid grid;
  ASSERT_TRUE(gw::ScanMapper::make_observed(g, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kUnknown), 100u);
  grid.clear_changes();
  const gw::ScanMapper mapper;
  l.scan(w, {0.5, 0.5, 0});
  EXPECT_NEAR(l.ranges()[0], 4.5f, 1e-6);
  gw::ScanMapper::Stats st;
  ASSERT_TRUE(mapper.integrate(l, {0.5, 0.5, 0}, l.ranges().data(), &grid, &st, &err)) << err;
  // Row iy = 5 (y in [0, 1]): cells x = 0..4 -> ix = 1..5 free, the wall cell ix = 6 occupied.
  for (int ix = 1; ix <= 5; ++ix) EXPECT_EQ(grid.at(ix, 5, 0), Cell::kFree) << ix;
  EXPECT_EQ(grid.at(6, 5, 0), Cell::kOccupied);
  EXPECT_EQ(grid.at(7, 5, 0), Cell::kUnknown);
  EXPECT_EQ(grid.at(0, 5, 0), Cell::kUnknown);
  EXPECT_EQ(st.freed, 5u);
  EXPECT_EQ(st.occupied, 1u);
  EXPECT_EQ(grid.count(Cell::kUnknown), 94u);
  EXPECT_FALSE(grid.changes().empty());  // through set(): tracked
  // Integrating the same scan again changes nothing.
  const auto version = grid.version();
  ASSERT_TRUE(mapper.integrate(l, {0.5, 0.5, 0}, l.ranges().data(), &grid, &st, &err));
  EXPECT_EQ(st.freed + st.occupied, 0u);
  EXPECT_EQ(grid.version(), version);
  // A max-range beam (backwards) clears 20 m but marks nothing: the row to x = -1.
  ASSERT_TRUE(mapper.integrate(l, {0.5, 0.5, M_PI}, l.scan(w, {0.5, 0.5, M_PI}), &grid, &st, &err));
  EXPECT_EQ(l.ranges()[0], kInfF);
  EXPECT_EQ(grid.at(0, 5, 0), Cell::kFree);
  EXPECT_EQ(st.occupied, 0u);
  EXPECT_EQ(grid.count(Cell::kOccupied), 1u);
  // A too-close return changes nothing.
  const float too_close = -kInfF;
  ASSERT_TRUE(mapper.integrate(l, {0.5, 2.5, 0}, &too_close, &grid, &st, &err));
  EXPECT_EQ(st.freed + st.occupied, 0u);
  // A one-layer grid is required.
  mppi::GridGeometry g3 = g;
  g3.size[2] = 3;
  mppi::VoxelGrid layered(g3, Cell::kUnknown);
  EXPECT_FALSE(mapper.integrate(l, {}, &layered, &err));
  EXPECT_NE(err.find("nz == 1"), std::string::npos) << err;
}

TEST(GroundWorldLidar, FullScanMapMatchesTheRasterisedWorld) {
  // A 360-beam scan from the middle of a walled room with a post: every cell
  // the mapper marks occupied is within a cell of an obstacle, every free cell
  // centre is in free space, and the post is seen.
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({-4, -4, 4, 4}, gw::Outside::kWall, &err));
  ASSERT_EQ(w.add_circle({{2, 1}, 0.6}, &err), 0);
  gw::LidarParams p;
  p.beams = 1440;
  p.max_range = 15;
  auto l = make(p);
  mppi::GridGeometry g;
  ASSERT_TRUE(gw::grid_geometry_for({-5, -5, 5, 5}, 0.25, &g, &err));
  mppi::VoxelGrid grid;
  ASSERT_TRUE(gw::ScanMapper::make_observed(g, &grid, &err));
  const gw::ScanMapper mapper;
  ASSERT_TRUE(mapper.integrate(l, {0, 0, 0.3}, l.scan(w, {0, 0, 0.3}), &grid, nullptr, &err)) << err;
  std::size_t occupied = 0, post = 0;
  for (int iy = 0; iy < grid.ny(); ++iy)
    for (int ix = 0; ix < grid.nx(); ++ix) {
      const auto c = grid.center(ix, iy, 0);
      const double d = w.signed_distance({c[0], c[1]});
      if (grid.at(ix, iy, 0) == Cell::kOccupied) {
        ++occupied;
        EXPECT_LE(d, 0.25 * std::sqrt(0.5) + 1e-9) << ix << " " << iy;
        post += std::hypot(c[0] - 2, c[1] - 1) < 1.0;
      } else if (grid.at(ix, iy, 0) == Cell::kFree) {
        EXPECT_GE(d, -0.25 * std::sqrt(0.5) - 1e-9) << ix << " " << iy;
      }
    }
  EXPECT_GT(post, 4u);
  EXPECT_GT(occupied, 100u);  // the room's walls: 4 x 32 cells, minus the post's shadow
  // Cells behind the post (its shadow) stay unknown.
  int ix, iy, iz;
  ASSERT_TRUE(grid.world_to_index(3.5, 1.75, 0.1, &ix, &iy, &iz));
  EXPECT_EQ(grid.at(ix, iy, 0), Cell::kUnknown);
}

TEST(GroundWorldLidar, ScanIntegrateAndFootprintQueriesDoNotAllocate) {
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({-6, -6, 6, 6}, gw::Outside::kWall, &err));
  for (int i = 0; i < 20; ++i) w.add_circle({{-5.0 + 0.5 * i, 3.0}, 0.2}, &err);
  w.add_box({{0, -3}, {2, 1}, 0.4}, &err);
  w.add_polygon({{2, 0}, {4, 0}, {3, 1}}, &err);
  gw::LidarParams p;
  p.beams = 360;
  p.noise_stddev = 0.01;
  auto l = make(p);
  mppi::GridGeometry g;
  ASSERT_TRUE(gw::grid_geometry_for({-6, -6, 6, 6}, 0.1, &g, &err));
  mppi::VoxelGrid grid;
  ASSERT_TRUE(gw::ScanMapper::make_observed(g, &grid, &err));
  const gw::ScanMapper mapper;
  gw::Footprint fp;
  ASSERT_TRUE(gw::Footprint::polygon({{-0.3, -0.2}, {0.3, -0.2}, {0.3, 0.2}, {-0.3, 0.2}}, &fp, &err));
  const gw::Footprint disc = gw::Footprint::circle(0.3);
  gw::ScanMapper::Stats st;
  double sink = 0;
  const long before = g_allocations.load();
  for (int k = 0; k < 20; ++k) {
    const gw::Pose2 pose{-1.0 + 0.1 * k, 0.5, 0.2 * k};
    l.scan(w, pose);
    ASSERT_TRUE(mapper.integrate(l, pose, l.ranges().data(), &grid, &st, nullptr));
    sink += w.clearance(fp, pose).distance + w.clearance(disc, pose).distance;
    sink += w.collides(fp, pose) + w.nearest({pose.x, pose.y}).distance;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  // The counter sees allocations (this one escapes into err).
  err.assign(200, 'x');
  EXPECT_GT(g_allocations.load() - before, 0);
  EXPECT_EQ(err.size(), 200u);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GT(grid.count(Cell::kFree), 1000u);
}

TEST(GroundWorldLidar, MapperClipsBeamsToTheGridAndRejectsBadPoses) {
  // Sensor 3 m left of a 4 m x 1 m grid, beam along +x to a wall at x = 3.
  gw::World2D w;
  std::string err;
  ASSERT_GE(w.add_box({{3.5, 0.5}, {1, 4}, 0}, &err), 0);
  gw::LidarParams p;
  p.beams = 1;
  p.fov = 0.1;
  p.max_range = 50;
  auto l = make(p);
  mppi::GridGeometry g;
  ASSERT_TRUE(gw::grid_geometry_for({0, 0, 4, 1}, 1.0, &g, &err));
  mppi::VoxelGrid grid;
  ASSERT_TRUE(gw::ScanMapper::make_observed(g, &grid, &err));
  const gw::ScanMapper mapper;
  const gw::Pose2 pose{-3, 0.5, 0};
  l.scan(w, pose);
  EXPECT_NEAR(l.ranges()[0], 6.0f, 1e-6);
  ASSERT_TRUE(mapper.integrate(l, pose, &grid, &err)) << err;
  EXPECT_EQ(grid.at(0, 0, 0), Cell::kFree);
  EXPECT_EQ(grid.at(2, 0, 0), Cell::kFree);
  EXPECT_EQ(grid.at(3, 0, 0), Cell::kOccupied);
  // A beam that misses the grid entirely, from far away, changes nothing.
  gw::ScanMapper::Stats st;
  const float far = 40.0f;
  ASSERT_TRUE(mapper.integrate(l, {-1e12, 7, 0}, &far, &grid, &st, &err)) << err;
  EXPECT_EQ(st.freed + st.occupied, 0u);
  // A non-finite pose: an error, nothing changed; the scan itself is NaN.
  const auto version = grid.version();
  EXPECT_FALSE(mapper.integrate(l, {std::nan(""), 0, 0}, &grid, &err));
  EXPECT_NE(err.find("not finite"), std::string::npos) << err;
  EXPECT_EQ(grid.version(), version);
  l.scan(w, {0, std::nan(""), 0});
  EXPECT_TRUE(std::isnan(l.ranges()[0]));
}
