// Rasterisation onto a one-layer VoxelGrid: centre and conservative modes, inflation, walls.
#include <gtest/gtest.h>

#include "mppi/ground_world/rasterize.hpp"

namespace gw = mppi::ground_world;
using mppi::Cell;

namespace {
mppi::VoxelGrid grid_over(const gw::Rect& r, double res) {
  mppi::GridGeometry g;
  std::string err;
  EXPECT_TRUE(gw::grid_geometry_for(r, res, &g, &err)) << err;
  return mppi::VoxelGrid(g, Cell::kUnknown);
}
}  // namespace

TEST(GroundWorldRasterize, GeometryCoversTheRect) {
  mppi::GridGeometry g;
  std::string err;
  ASSERT_TRUE(gw::grid_geometry_for({-1, -2, 3, 1}, 0.5, &g, &err)) << err;
  EXPECT_EQ(g.size[0], 8);
  EXPECT_EQ(g.size[1], 6);
  EXPECT_EQ(g.size[2], 1);
  EXPECT_EQ(g.origin[0], -1);
  EXPECT_FALSE(gw::grid_geometry_for({0, 0, 1, 1}, 0.0, &g, &err));
  EXPECT_NE(err.find("resolution"), std::string::npos) << err;
}

TEST(GroundWorldRasterize, CenterModeCircle) {
  gw::World2D w;
  std::string err;
  ASSERT_GE(w.add_circle({{5, 5}, 1.2}, &err), 0) << err;
  auto grid = grid_over({0, 0, 10, 10}, 1.0);
  ASSERT_TRUE(gw::rasterize(w, {}, &grid, &err)) << err;
  EXPECT_TRUE(grid.all_dirty());
  // Centres (4.5|5.5, 4.5|5.5) are 0.71 from (5, 5): the 2 x 2 block; (3.5, 4.5) is 1.58 away.
  EXPECT_EQ(grid.count(Cell::kOccupied), 4u);
  EXPECT_EQ(grid.count(Cell::kUnknown), 0u);
  EXPECT_EQ(grid.at(4, 4, 0), Cell::kOccupied);
  EXPECT_EQ(grid.at(5, 5, 0), Cell::kOccupied);
  EXPECT_EQ(grid.at(3, 4, 0), Cell::kFree);
  // Every cell agrees with the exact query at its centre.
  for (int iy = 0; iy < 10; ++iy)
    for (int ix = 0; ix < 10; ++ix) {
      const auto c = grid.center(ix, iy, 0);
      EXPECT_EQ(grid.at(ix, iy, 0) == Cell::kOccupied, w.inside({c[0], c[1]})) << ix << " " << iy;
    }
  // Inflated by 1: centres within 2.2 of (5, 5): offsets (0.5|1.5, 0.5|1.5) at sqrt(0.5),
  // sqrt(2.5), sqrt(4.5) are in, (0.5, 2.5) at sqrt(6.5) is out -> the 4 x 4 block.
  gw::RasterOptions opt;
  opt.inflation = 1.0;
  ASSERT_TRUE(gw::rasterize(w, opt, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 16u);
  EXPECT_EQ(grid.at(5, 7, 0), Cell::kFree);
  EXPECT_EQ(grid.at(6, 6, 0), Cell::kOccupied);
}

TEST(GroundWorldRasterize, ConservativeModeCatchesThinObstacles) {
  gw::World2D w;
  std::string err;
  // A 0.1 m thick wall along y = 5.2 from x = 1 to 9: it covers no cell centre.
  ASSERT_GE(w.add_box({{5, 5.2}, {8, 0.1}, 0}, &err), 0) << err;
  auto grid = grid_over({0, 0, 10, 10}, 1.0);
  ASSERT_TRUE(gw::rasterize(w, {}, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 0u);
  gw::RasterOptions opt;
  opt.mode = gw::RasterMode::kConservative;
  ASSERT_TRUE(gw::rasterize(w, opt, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 8u);  // row iy = 5, ix = 1..8
  for (int ix = 1; ix <= 8; ++ix) EXPECT_EQ(grid.at(ix, 5, 0), Cell::kOccupied);
  // A box exactly on cell borders does not bleed into its neighbours.
  gw::World2D aligned;
  ASSERT_GE(aligned.add_box({{5, 5}, {2, 2}, 0}, &err), 0);
  ASSERT_TRUE(gw::rasterize(aligned, opt, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 4u);
  // With inflation 0.5: the ring of cells touching it too (4 x 4).
  opt.inflation = 0.5;
  ASSERT_TRUE(gw::rasterize(aligned, opt, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 16u);
  // A rotated thin polygon sliver.
  gw::World2D sliver;
  ASSERT_GE(sliver.add_polygon({{0.5, 0.5}, {9.5, 9.4}, {9.5, 9.5}}, &err), 0) << err;
  opt.inflation = 0.0;
  ASSERT_TRUE(gw::rasterize(sliver, opt, &grid, &err)) << err;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(grid.at(i, i, 0), Cell::kOccupied) << i;
}

TEST(GroundWorldRasterize, WallsAndErrors) {
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(w.set_bounds({1, 1, 9, 9}, gw::Outside::kWall, &err));
  auto grid = grid_over({0, 0, 10, 10}, 1.0);
  ASSERT_TRUE(gw::rasterize(w, {}, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 100u - 64u);  // the outer ring
  gw::RasterOptions opt;
  opt.walls = false;
  ASSERT_TRUE(gw::rasterize(w, opt, &grid, &err)) << err;
  EXPECT_EQ(grid.count(Cell::kOccupied), 0u);
  opt.walls = true;
  opt.inflation = -1;
  EXPECT_FALSE(gw::rasterize(w, opt, &grid, &err));
  EXPECT_NE(err.find("inflation"), std::string::npos) << err;
  mppi::GridGeometry g3;
  g3.size = {4, 4, 2};
  mppi::VoxelGrid layered(g3, Cell::kUnknown);
  EXPECT_FALSE(gw::rasterize(w, {}, &layered, &err));
  EXPECT_NE(err.find("nz == 1"), std::string::npos) << err;
  EXPECT_EQ(layered.count(Cell::kUnknown), 32u);
}
