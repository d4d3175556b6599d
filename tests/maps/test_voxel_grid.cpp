// VoxelGrid: indexing, per-axis resolution, outside policy, change tracking,
// save/load round trip and corrupted files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "mppi/voxel_grid.hpp"
#include "common/maps_test_util.hpp"

using mppi::Cell;
using mppi::GridGeometry;
using mppi::VoxelGrid;

namespace {
GridGeometry paper_geometry() {
  GridGeometry g;
  g.size = {40, 40, 43};
  g.resolution = {1.0, 1.0, 0.2};
  g.origin = {0.0, 0.0, 0.0};
  return g;
}
}  // namespace

TEST(VoxelGrid, GeometryValidation) {
  std::string err;
  EXPECT_TRUE(paper_geometry().IsValid(&err)) << err;
  GridGeometry g = paper_geometry();
  g.resolution[2] = 0.0;
  EXPECT_FALSE(g.IsValid(&err));
  EXPECT_NE(err.find("resolution along z"), std::string::npos) << err;
  g = paper_geometry();
  g.resolution[0] = -1.0;
  EXPECT_FALSE(g.IsValid(&err));
  g = paper_geometry();
  g.size[1] = 0;
  EXPECT_FALSE(g.IsValid(&err));
  EXPECT_NE(err.find("size along y"), std::string::npos) << err;
  g = paper_geometry();
  g.origin[0] = std::nan("");
  EXPECT_FALSE(g.IsValid(&err));
  g = paper_geometry();
  g.size = {100000, 100000, 100};
  EXPECT_FALSE(g.IsValid(&err));
  g = paper_geometry();
  g.origin[1] = 2e62;  // found by fuzz_grid: centres would lose all precision
  EXPECT_FALSE(g.IsValid(&err));
  EXPECT_NE(err.find("within +-1e+07 m"), std::string::npos) << err;
  g = paper_geometry();
  g.resolution[0] = 1e-9;
  EXPECT_FALSE(g.IsValid(&err));
}

TEST(VoxelGrid, IndexCenterRoundTripPerAxisResolution) {
  GridGeometry g = paper_geometry();
  g.origin = {-1.5, -2.0, 0.1};
  VoxelGrid grid(g, Cell::kFree);
  EXPECT_EQ(grid.cell_count(), 40u * 40u * 43u);
  for (int iz = 0; iz < grid.nz(); iz += 3)
    for (int iy = 0; iy < grid.ny(); iy += 7)
      for (int ix = 0; ix < grid.nx(); ix += 5) {
        const auto c = grid.center(ix, iy, iz);
        int jx = -1, jy = -1, jz = -1;
        ASSERT_TRUE(grid.world_to_index(c[0], c[1], c[2], &jx, &jy, &jz));
        EXPECT_EQ(jx, ix);
        EXPECT_EQ(jy, iy);
        EXPECT_EQ(jz, iz);
      }
  // Per-axis resolution: z layers of 0.2 m, x/y cells of 1 m.
  auto c = grid.center(0, 0, 0);
  EXPECT_DOUBLE_EQ(c[0], -1.0);
  EXPECT_DOUBLE_EQ(c[1], -1.5);
  EXPECT_NEAR(c[2], 0.2, 1e-12);
  c = grid.center(3, 2, 10);
  EXPECT_DOUBLE_EQ(c[0], 2.0);
  EXPECT_DOUBLE_EQ(c[1], 0.5);
  EXPECT_NEAR(c[2], 0.1 + 10 * 0.2 + 0.1, 1e-12);
  int ix, iy, iz;
  ASSERT_TRUE(grid.world_to_index(0.49, 0.99, 3.05, &ix, &iy, &iz));
  EXPECT_EQ(ix, 1);   // [-0.5, 0.5)
  EXPECT_EQ(iy, 2);   // [0, 1)
  EXPECT_EQ(iz, 14);  // [2.9, 3.1)
  // Min corner inside, max corner outside.
  EXPECT_TRUE(grid.contains_point(-1.5, -2.0, 0.1));
  EXPECT_FALSE(grid.contains_point(38.5, 0, 1));
  EXPECT_FALSE(grid.contains_point(0, 38.0, 1));
  EXPECT_FALSE(grid.contains_point(0, 0, 0.1 + 43 * 0.2 + 1e-9));
  EXPECT_FALSE(grid.contains_point(-1.6, 0, 1));
  EXPECT_FALSE(grid.contains_point(std::nan(""), 0, 1));
  EXPECT_EQ(grid.index(1, 2, 3), (3u * 40u + 2u) * 40u + 1u);
}

TEST(VoxelGrid, AtPointMatchesWorldToIndex) {
  VoxelGrid grid(paper_geometry(), Cell::kFree);
  grid.set(23, 38, 7, Cell::kOccupied);
  grid.set(0, 0, 0, Cell::kUnknown);
  EXPECT_EQ(grid.at_point(23.5f, 38.5f, 1.5f), Cell::kOccupied);
  EXPECT_EQ(grid.at_point(23.01f, 38.99f, 1.41f), Cell::kOccupied);
  EXPECT_EQ(grid.at_point(22.99f, 38.5f, 1.5f), Cell::kFree);
  EXPECT_EQ(grid.at_point(0.1f, 0.1f, 0.1f), Cell::kUnknown);
  EXPECT_EQ(grid.at(23, 38, 7), Cell::kOccupied);
  EXPECT_EQ(grid.count(Cell::kOccupied), 1u);
  EXPECT_EQ(grid.count(Cell::kUnknown), 1u);
  EXPECT_EQ(grid.count(Cell::kFree), grid.cell_count() - 2);
}

TEST(VoxelGrid, OutsidePolicy) {
  VoxelGrid grid(paper_geometry(), Cell::kFree);
  for (Cell c : {Cell::kFree, Cell::kUnknown, Cell::kOccupied}) {
    grid.set_outside(c);
    EXPECT_EQ(grid.outside(), c);
    EXPECT_EQ(grid.at_point(-0.1f, 5.f, 1.f), c);
    EXPECT_EQ(grid.at_point(5.f, 40.5f, 1.f), c);
    EXPECT_EQ(grid.at_point(5.f, 5.f, -0.01f), c);
    EXPECT_EQ(grid.at_point(5.f, 5.f, 9.f), c);
    EXPECT_EQ(grid.at_point(std::nanf(""), 5.f, 1.f), c);
    EXPECT_EQ(grid.at(-1, 0, 0), c);
    EXPECT_EQ(grid.at(0, 0, 43), c);
    EXPECT_EQ(grid.at_point(5.f, 5.f, 1.f), Cell::kFree);
  }
}

TEST(VoxelGrid, ChangeTracking) {
  VoxelGrid grid(paper_geometry(), Cell::kUnknown);
  EXPECT_TRUE(grid.all_dirty());  // a fresh grid must be uploaded whole
  grid.clear_changes();
  EXPECT_FALSE(grid.all_dirty());
  EXPECT_TRUE(grid.changes().empty());
  const auto v0 = grid.version();
  grid.set(5, 5, 5, Cell::kUnknown);  // no change: nothing recorded
  EXPECT_EQ(grid.version(), v0);
  EXPECT_TRUE(grid.changes().empty());
  grid.set(5, 5, 5, Cell::kFree);
  grid.set(6, 5, 5, Cell::kOccupied);  // adjacent: merged
  grid.set(7, 5, 5, Cell::kFree);
  EXPECT_GT(grid.version(), v0);
  ASSERT_EQ(grid.changes().size(), 1u);
  EXPECT_EQ(grid.changes()[0].first, grid.index(5, 5, 5));
  EXPECT_EQ(grid.changes()[0].last, grid.index(7, 5, 5));
  grid.set(5, 9, 5, Cell::kFree);  // elsewhere: new range
  ASSERT_EQ(grid.changes().size(), 2u);
  EXPECT_EQ(grid.changes()[1].first, grid.index(5, 9, 5));
  EXPECT_EQ(grid.changes()[1].last, grid.index(5, 9, 5));
  grid.set(-1, 0, 0, Cell::kFree);  // outside: ignored
  EXPECT_EQ(grid.changes().size(), 2u);
  grid.clear_changes();
  EXPECT_TRUE(grid.changes().empty());

  // copy_from records exactly the differing runs.
  VoxelGrid other(paper_geometry(), Cell::kUnknown);
  other.set(5, 5, 5, Cell::kFree);
  other.set(6, 5, 5, Cell::kOccupied);
  other.set(7, 5, 5, Cell::kFree);
  other.set(5, 9, 5, Cell::kFree);
  other.set(10, 10, 10, Cell::kOccupied);
  other.set(11, 10, 10, Cell::kOccupied);
  const auto v1 = grid.version();
  grid.copy_from(other);
  ASSERT_EQ(grid.changes().size(), 1u);
  EXPECT_EQ(grid.changes()[0].first, grid.index(10, 10, 10));
  EXPECT_EQ(grid.changes()[0].last, grid.index(11, 10, 10));
  EXPECT_GT(grid.version(), v1);
  EXPECT_EQ(std::memcmp(grid.data(), other.data(), grid.cell_count()), 0);
  grid.clear_changes();
  const auto v2 = grid.version();
  grid.copy_from(other);  // identical: nothing
  EXPECT_TRUE(grid.changes().empty());
  EXPECT_EQ(grid.version(), v2);

  // Too many scattered changes degrade to all-dirty instead of allocating.
  for (int iz = 0; iz < 43; ++iz)
    for (int iy = 0; iy < 40; ++iy)
      for (int ix = 0; ix < 40; ix += 2) grid.set(ix, iy, iz, Cell::kOccupied);
  EXPECT_TRUE(grid.all_dirty());
  EXPECT_TRUE(grid.changes().empty());

  // mutable_data() marks everything dirty.
  grid.clear_changes();
  const auto v3 = grid.version();
  grid.mutable_data()[0] = 1;
  EXPECT_TRUE(grid.all_dirty());
  EXPECT_GT(grid.version(), v3);

  // copy_from a grid of another geometry adopts it.
  GridGeometry small;
  small.size = {3, 4, 5};
  VoxelGrid s(small, Cell::kOccupied);
  grid.clear_changes();
  grid.copy_from(s);
  EXPECT_EQ(grid.geometry(), small);
  EXPECT_EQ(grid.count(Cell::kOccupied), 60u);
  EXPECT_TRUE(grid.all_dirty());
}

TEST(VoxelGrid, SaveLoadRoundTrip) {
  GridGeometry g;
  g.size = {7, 5, 4};
  g.resolution = {1.0, 0.5, 0.2};
  g.origin = {-1.5, 2.25, 0.1};
  VoxelGrid grid(g, Cell::kFree);
  grid.set(0, 0, 0, Cell::kOccupied);
  grid.set(6, 4, 3, Cell::kUnknown);
  grid.set(3, 2, 1, Cell::kOccupied);
  grid.set(2, 1, 2, Cell::kUnknown);
  const std::string path = maps_test::temp_path("roundtrip.mppigrid");
  std::string err;
  ASSERT_TRUE(grid.save(path, &err)) << err;
  VoxelGrid back;
  back.set_outside(Cell::kOccupied);
  ASSERT_TRUE(VoxelGrid::load(path, &back, &err)) << err;
  EXPECT_EQ(back.geometry(), g);
  ASSERT_EQ(back.cell_count(), grid.cell_count());
  EXPECT_EQ(std::memcmp(back.data(), grid.data(), grid.cell_count()), 0);
  EXPECT_EQ(back.outside(), Cell::kOccupied);  // the caller's policy is kept
  EXPECT_TRUE(back.all_dirty());
  EXPECT_EQ(back.at_point(-1.f, 2.5f, 0.2f), Cell::kOccupied);

  // Text layout is what the format documents.
  const std::string text = maps_test::read_file(path);
  EXPECT_EQ(text.rfind("MPPIGRID 1 7 5 4 1 0.5 0.20000000000000001 -1.5 2.25 0.10000000000000001\nlayer 0\n#......\n", 0), 0u) << text.substr(0, 120);
  std::remove(path.c_str());
}

TEST(VoxelGrid, CommittedSampleLoads) {
  const std::string path = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/data/maps/small.mppigrid";
  VoxelGrid grid;
  std::string err;
  ASSERT_TRUE(VoxelGrid::load(path, &grid, &err)) << err;
  EXPECT_EQ(grid.nx(), 6);
  EXPECT_EQ(grid.ny(), 4);
  EXPECT_EQ(grid.nz(), 3);
  EXPECT_GT(grid.count(Cell::kOccupied), 0u);
  EXPECT_GT(grid.count(Cell::kUnknown), 0u);
}

namespace {
struct BadCase {
  const char* name;
  std::string text;
  const char* location;  // expected "file:line:col"
  const char* cause;     // expected substring
};
}  // namespace

TEST(VoxelGrid, CorruptedFilesGiveOneLineErrors) {
  const std::string ok_rows = "layer 0\n..\n#?\n";
  const std::vector<BadCase> cases = {
      {"empty", "", ":1:1:", "empty file"},
      {"magic", "P6 2 2\n", ":1:1:", "not an MPPI grid file"},
      {"version", "MPPIGRID 2 2 2 1 1 1 1 0 0 0\n" + ok_rows, ":1:10:", "unsupported format version"},
      {"fields", "MPPIGRID 1 2 2 1 1 1 1 0 0\n" + ok_rows, ":1:", "header has 10 fields"},
      {"nx not int", "MPPIGRID 1 2.5 2 1 1 1 1 0 0 0\n" + ok_rows, ":1:12:", "nx '2.5' is not an integer"},
      {"negative size", "MPPIGRID 1 2 -2 1 1 1 1 0 0 0\n" + ok_rows, ":1:14:", "ny = -2 is out of range"},
      {"zero resolution", "MPPIGRID 1 2 2 1 1 0 1 0 0 0\n" + ok_rows, ":1:20:", "resolution ry = 0 must be > 0"},
      {"negative resolution", "MPPIGRID 1 2 2 1 -1 1 1 0 0 0\n" + ok_rows, ":1:18:", "resolution rx = -1 must be > 0"},
      {"nan origin", "MPPIGRID 1 2 2 1 1 1 1 nan 0 0\n" + ok_rows, ":1:24:", "ox 'nan' is not a finite number"},
      {"huge", "MPPIGRID 1 100000 100000 100000 1 1 1 0 0 0\n" + ok_rows, ":1:1:", "larger than the limit"},
      {"truncated", "MPPIGRID 1 4 4 2 1 1 1 0 0 0\n" + ok_rows, ":2:1:", "too short"},
      {"missing layer", "MPPIGRID 1 2 2 2 1 1 1 0 0 0\n" + ok_rows + "\n\n\n\n", ":5:1:", "expected 'layer 1'"},
      {"bad cell", "MPPIGRID 1 2 2 1 1 1 1 0 0 0\nlayer 0\n..\n#x\n", ":4:2:", "invalid cell 'x'"},
      {"short row", "MPPIGRID 1 3 2 1 1 1 1 0 0 0\nlayer 0\n...\n..\n....\n", ":4:3:", "row 1 of layer 0 has 2 cells"},
      {"long row", "MPPIGRID 1 2 2 1 1 1 1 0 0 0\nlayer 0\n...\n..\n", ":3:3:", "has 3 cells, the header declares nx = 2"},
      {"bad layer", "MPPIGRID 1 2 2 1 1 1 1 0 0 0\nlayer 1\n..\n..\n", ":2:1:", "expected 'layer 0'"},
      {"trailing", "MPPIGRID 1 2 2 1 1 1 1 0 0 0\n" + ok_rows + "layer 1\n..\n..\n", ":5:1:", "unexpected data after the last layer"},
      {"binary", std::string("MPPIGRID 1 2 2 1 1 1 1 0 0 0\nlayer 0\n.\0\n..\n", 43), ":3:2:", "invalid cell '\\x00'"},
  };
  for (const auto& c : cases) {
    VoxelGrid grid(paper_geometry(), Cell::kOccupied);
    std::string err;
    EXPECT_FALSE(VoxelGrid::parse(c.text, "bad.mppigrid", &grid, &err)) << c.name;
    EXPECT_EQ(err.rfind("bad.mppigrid", 0), 0u) << c.name << ": " << err;
    EXPECT_NE(err.find(c.location), std::string::npos) << c.name << ": " << err;
    EXPECT_NE(err.find(c.cause), std::string::npos) << c.name << ": " << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << c.name << ": " << err;
    // On failure the target is untouched.
    EXPECT_EQ(grid.geometry(), paper_geometry()) << c.name;
    EXPECT_EQ(grid.count(Cell::kOccupied), grid.cell_count()) << c.name;
  }
  // Tolerated: CRLF line ends and trailing blank lines.
  VoxelGrid grid;
  std::string err;
  EXPECT_TRUE(VoxelGrid::parse("MPPIGRID 1 2 2 1 1 1 1 0 0 0\r\nlayer 0\r\n..\r\n#?\r\n\r\n\n", "crlf", &grid, &err)) << err;
  EXPECT_EQ(grid.at(0, 1, 0), Cell::kOccupied);
  EXPECT_EQ(grid.at(1, 1, 0), Cell::kUnknown);
  // Missing file.
  EXPECT_FALSE(VoxelGrid::load("/nonexistent/dir/x.mppigrid", &grid, &err));
  EXPECT_NE(err.find("/nonexistent/dir/x.mppigrid: cannot open"), std::string::npos) << err;
}
