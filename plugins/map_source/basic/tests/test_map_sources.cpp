// ground_truth, fov_observer and grid_file map sources.
#include <gtest/gtest.h>

// update() must not allocate: this file emits the binary's counting operator new.
#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
#include "common/alloc_counter.hpp"

#include <cmath>
#include <cstring>
#include <string>

#include <sys/stat.h>

#include "basic.hpp"
#include "octomap_stream.hpp"
#include "forest.hpp"
#include "common/maps_test_util.hpp"
#include "mppi/mission.hpp"
#ifdef MPPI_MAPS_WITH_OCTOMAP
#include "tiny_octree.hpp"
#endif

using mppi::Cell;
using mppi::GridGeometry;
using mppi::InitContext;
using mppi::MapUpdateInput;
using mppi::ParameterDeclarer;
using mppi::Reference;
using mppi::VoxelGrid;
using maps_test::set_param;
using S = std::string;
using V = std::vector<double>;

namespace {

template <class Source>
struct Configured {
  Source src;
  ParameterDeclarer decl;
  Configured() { src.declare_parameters(decl); }
  bool init(const VoxelGrid* world, std::string* err, const mppi::MissionSpec* mission = nullptr,
            const std::string& config_dir = "") {
    InitContext ctx;
    ctx.instance = "map";
    ctx.world = world;
    ctx.mission = mission;
    ctx.config_dir = config_dir;
    return src.init(ctx, err);
  }
};

// A 10 x 10 x N world like the paper's layer figure, with a pattern that
// makes every cell's value depend on its position.
VoxelGrid pattern_world(int nz = 6) {
  GridGeometry g;
  g.size = {10, 10, nz};
  g.resolution = {1.0, 1.0, 1.0};
  VoxelGrid w(g, Cell::kFree);
  for (int iz = 0; iz < nz; ++iz)
    for (int iy = 0; iy < 10; ++iy)
      for (int ix = 0; ix < 10; ++ix)
        if ((ix * 7 + iy * 3 + iz) % 4 == 0) w.set(ix, iy, iz, Cell::kOccupied);
  w.clear_changes();
  return w;
}

MapUpdateInput at(const VoxelGrid& w, int ix, int iy, int iz, double yaw = 0.0) {
  MapUpdateInput in;
  const auto c = w.center(ix, iy, iz);
  in.position = {c[0], c[1], c[2]};
  in.yaw = yaw;
  return in;
}

// Cells of `map` that are known, and check they equal the world's.
int known_cells(const VoxelGrid& map, const VoxelGrid& world) {
  int n = 0;
  for (std::size_t i = 0; i < map.cell_count(); ++i) {
    if (map.data()[i] == -1) continue;
    ++n;
    EXPECT_EQ(map.data()[i], world.data()[i]) << "cell " << i;
  }
  return n;
}

}  // namespace

TEST(GroundTruth, CopiesWorldAndFollowsChanges) {
  VoxelGrid world = pattern_world();
  Configured<mppi::maps::GroundTruthSource> gt;
  ASSERT_TRUE(set_param(gt.decl, "outside", S("occupied")));
  std::string err;
  ASSERT_TRUE(gt.init(&world, &err)) << err;
  VoxelGrid map;
  gt.src.initialize(map);
  EXPECT_EQ(map.geometry(), world.geometry());
  EXPECT_EQ(std::memcmp(map.data(), world.data(), world.cell_count()), 0);
  EXPECT_EQ(map.outside(), Cell::kOccupied);
  map.clear_changes();
  // No world change: nothing happens, and nothing is allocated.
  mppi_test::AllocationScope allocs;
  gt.src.update(at(world, 1, 1, 1), map);
  EXPECT_TRUE(map.changes().empty());
  world.set(4, 4, 4, world.at(4, 4, 4) == Cell::kFree ? Cell::kOccupied : Cell::kFree);
  gt.src.update(at(world, 1, 1, 1), map);
  EXPECT_EQ(allocs.stop(), 0);
  ASSERT_EQ(map.changes().size(), 1u);
  EXPECT_EQ(map.changes()[0].first, map.index(4, 4, 4));
  EXPECT_EQ(std::memcmp(map.data(), world.data(), world.cell_count()), 0);
  // Without a world it refuses with a one-line reason.
  Configured<mppi::maps::GroundTruthSource> none;
  EXPECT_FALSE(none.init(nullptr, &err));
  EXPECT_NE(err.find("add a `world` map source"), std::string::npos) << err;
}

// The paper's example: robot at (0, 0, l3), a 3 x 3 x 3 field of view; the
// layers l2 to l4 of M_mppi are updated, the others stay unknown.
TEST(FovObserver, PaperExampleOnlyLayers2To4Change) {
  VoxelGrid world = pattern_world(6);
  Configured<mppi::maps::FovObserverSource> fov;
  ASSERT_TRUE(set_param(fov.decl, "fov", V{3, 3, 3}));
  ASSERT_TRUE(set_param(fov.decl, "units", S("cells")));
  ASSERT_TRUE(set_param(fov.decl, "orientation", S("yaw")));
  std::string err;
  ASSERT_TRUE(fov.init(&world, &err)) << err;
  EXPECT_EQ(fov.src.mask_cells(), (std::array<int, 3>{3, 3, 3}));
  VoxelGrid map;
  fov.src.initialize(map);
  EXPECT_EQ(map.count(Cell::kUnknown), map.cell_count());  // M_mppi starts at -1
  map.clear_changes();
  // Robot in layer l3 (index 2) at the map's corner cell, heading +x.
  fov.src.update(at(world, 0, 0, 2), map);
  for (int iz = 0; iz < 6; ++iz) {
    int known = 0;
    for (int iy = 0; iy < 10; ++iy)
      for (int ix = 0; ix < 10; ++ix)
        if (map.at(ix, iy, iz) != Cell::kUnknown) {
          ++known;
          EXPECT_EQ(map.at(ix, iy, iz), world.at(ix, iy, iz));
          EXPECT_LE(ix, 2);  // the robot's cell and two ahead
          EXPECT_LE(iy, 1);  // the mask's left column is outside the map
        }
    if (iz >= 1 && iz <= 3) EXPECT_EQ(known, 6) << "layer l" << iz + 1;  // 3 x 3 clipped to 3 x 2
    else EXPECT_EQ(known, 0) << "layer l" << iz + 1 << " must not change";
  }
  // Change tracking covers exactly the written cells (one range per row).
  std::size_t tracked = 0;
  for (const auto& r : map.changes()) tracked += r.last - r.first + 1;
  EXPECT_EQ(tracked, 18u);
  // Heading +y at 45 degrees... turn to +y: the mask now extends along y.
  VoxelGrid map2;
  fov.src.initialize(map2);
  fov.src.update(at(world, 0, 0, 2, M_PI / 2), map2);
  EXPECT_NE(map2.at(0, 2, 2), Cell::kUnknown);
  EXPECT_NE(map2.at(1, 2, 2), Cell::kUnknown);
  EXPECT_EQ(map2.at(2, 0, 2), Cell::kUnknown);
  EXPECT_EQ(known_cells(map2, world), 18);
}

TEST(FovObserver, FullMaskInTheMiddleAndCentredAnchor) {
  VoxelGrid world = pattern_world(8);
  Configured<mppi::maps::FovObserverSource> fov;
  ASSERT_TRUE(set_param(fov.decl, "fov", V{3, 3, 3}));
  ASSERT_TRUE(set_param(fov.decl, "units", S("cells")));
  ASSERT_TRUE(set_param(fov.decl, "orientation", S("yaw")));
  std::string err;
  ASSERT_TRUE(fov.init(&world, &err)) << err;
  VoxelGrid map;
  fov.src.initialize(map);
  fov.src.update(at(world, 5, 5, 4), map);  // forward: x 5..7, y 4..6, z 3..5
  EXPECT_EQ(known_cells(map, world), 27);
  for (int iz = 3; iz <= 5; ++iz)
    for (int iy = 4; iy <= 6; ++iy)
      for (int ix = 5; ix <= 7; ++ix) EXPECT_EQ(map.at(ix, iy, iz), world.at(ix, iy, iz));
  // Facing -x (yaw = pi) the mask extends to x 3..5.
  VoxelGrid back;
  fov.src.initialize(back);
  fov.src.update(at(world, 5, 5, 4, M_PI), back);
  EXPECT_EQ(known_cells(back, world), 27);
  EXPECT_NE(back.at(3, 5, 4), Cell::kUnknown);
  EXPECT_EQ(back.at(6, 5, 4), Cell::kUnknown);

  Configured<mppi::maps::FovObserverSource> ctr;
  ASSERT_TRUE(set_param(ctr.decl, "fov", V{3, 3, 3}));
  ASSERT_TRUE(set_param(ctr.decl, "units", S("cells")));
  ASSERT_TRUE(set_param(ctr.decl, "anchor", S("centered")));
  ASSERT_TRUE(set_param(ctr.decl, "orientation", S("yaw")));
  ASSERT_TRUE(ctr.init(&world, &err)) << err;
  VoxelGrid c;
  ctr.src.initialize(c);
  c.clear_changes();
  mppi_test::AllocationScope allocs;
  ctr.src.update(at(world, 5, 5, 4), c);  // x 4..6, y 4..6, z 3..5
  EXPECT_EQ(allocs.stop(), 0) << "update() allocated";
  EXPECT_EQ(known_cells(c, world), 27);
  EXPECT_NE(c.at(4, 4, 3), Cell::kUnknown);
  EXPECT_NE(c.at(6, 6, 5), Cell::kUnknown);
  EXPECT_EQ(c.at(7, 5, 4), Cell::kUnknown);
  EXPECT_EQ(c.at(5, 5, 6), Cell::kUnknown);
  // Outside the map entirely: nothing changes, nothing breaks.
  MapUpdateInput far;
  far.position = {100.0, -50.0, 3.0};
  ctr.src.update(far, c);
  far.position = {std::nan(""), 0.0, 0.0};
  ctr.src.update(far, c);
  EXPECT_EQ(known_cells(c, world), 27);
}

TEST(FovObserver, OrientationRules) {
  VoxelGrid world = pattern_world(4);
  mppi::MissionSpec mission;
  mission.start_position = {0.5, 0.5, 1.5};
  Reference ref;
  ref.goal.position = {0.5, 9.5, 1.5};       // G1 straight along +y from the start
  const std::array<double, 3> g2{9.5, 9.5, 1.5};  // G2 along +x from G1
  ref.goal_index = 0;
  auto make = [&](const char* rule, Configured<mppi::maps::FovObserverSource>* f) {
    ASSERT_TRUE(set_param(f->decl, "fov", V{5, 1, 1}));
    ASSERT_TRUE(set_param(f->decl, "units", S("cells")));
    ASSERT_TRUE(set_param(f->decl, "orientation", S(rule)));
    std::string err;
    ASSERT_TRUE(f->init(&world, &err, &mission)) << err;
  };
  MapUpdateInput in;
  in.position = {5.5, 2.5, 1.5};
  in.yaw = 0.3;
  in.reference = &ref;
  {
    Configured<mppi::maps::FovObserverSource> f;
    make("goal_angle", &f);
    VoxelGrid m;
    f.src.initialize(m);
    f.src.update(in, m);
    EXPECT_NEAR(f.src.last_angle(), M_PI / 2, 1e-12);  // leg start -> G1
    for (int k = 0; k < 5; ++k) EXPECT_NE(m.at(5, 2 + k, 1), Cell::kUnknown);
    EXPECT_EQ(known_cells(m, world), 5);
    // G1 reached: the leg G1 -> G2 points along +x.
    Reference r2 = ref;
    r2.goal.position = g2;
    r2.goal_index = 1;
    in.reference = &r2;
    f.src.update(in, m);
    EXPECT_NEAR(f.src.last_angle(), 0.0, 1e-12);
    in.reference = &ref;
  }
  {
    Configured<mppi::maps::FovObserverSource> f;
    make("bearing", &f);
    VoxelGrid m;
    f.src.initialize(m);
    f.src.update(in, m);
    EXPECT_NEAR(f.src.last_angle(), std::atan2(7.0, -5.0), 1e-12);
  }
  {
    Configured<mppi::maps::FovObserverSource> f;
    make("yaw", &f);
    VoxelGrid m;
    f.src.initialize(m);
    f.src.update(in, m);
    EXPECT_NEAR(f.src.last_angle(), 0.3, 1e-12);
  }
}

TEST(FovObserver, PaperSettingsOnTheForest) {
  // 5 x 5 x 3 m at 1 x 1 x 0.2 m cells = 5 x 5 x 15 cells; mapping along a
  // path only ever reveals true cells and never allocates.
  Configured<mppi::maps::ForestSource> forest;
  ASSERT_TRUE(set_param(forest.decl, "mode", S("3d")));
  std::string err;
  ASSERT_TRUE(forest.init(nullptr, &err)) << err;
  const VoxelGrid& world = forest.src.grid();
  Configured<mppi::maps::FovObserverSource> fov;
  ASSERT_TRUE(fov.init(&world, &err)) << err;
  EXPECT_EQ(fov.src.mask_cells(), (std::array<int, 3>{5, 5, 15}));
  VoxelGrid map;
  fov.src.initialize(map);
  Reference ref;
  ref.goal.position = {23, 38, 1.5};
  MapUpdateInput in;
  in.reference = &ref;
  mppi_test::AllocationScope allocs;
  std::size_t last_unknown = map.count(Cell::kUnknown);
  for (int k = 0; k <= 40; ++k) {
    const double s = k / 40.0;
    in.position = {s * 23, s * 38, 0.2 + 1.3 * s};
    map.clear_changes();
    fov.src.update(in, map);
  }
  EXPECT_EQ(allocs.stop(), 0) << "update() allocated";
  EXPECT_LT(map.count(Cell::kUnknown), last_unknown);
  const int known = known_cells(map, world);
  EXPECT_GT(known, 20 * 5 * 9);
  EXPECT_GT(map.count(Cell::kOccupied), 0u);  // it saw cylinders on the way
}

TEST(FovObserver, BadInput) {
  VoxelGrid world = pattern_world(6);
  std::string err;
  {
    Configured<mppi::maps::FovObserverSource> f;
    ASSERT_TRUE(set_param(f.decl, "fov", V{11, 3, 3}));
    ASSERT_TRUE(set_param(f.decl, "units", S("cells")));
    EXPECT_FALSE(f.init(&world, &err));
    EXPECT_NE(err.find("field of view 11 x 3 x 3 cells (11 x 3 x 3 cells) is larger than the map (10 x 10 x 6 cells"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
  }
  {
    Configured<mppi::maps::FovObserverSource> f;
    ASSERT_TRUE(set_param(f.decl, "fov", V{5, 5, 7}));  // metres at 1 m layers: 7 > 6
    EXPECT_FALSE(f.init(&world, &err));
    EXPECT_NE(err.find("larger than the map"), std::string::npos) << err;
  }
  {
    Configured<mppi::maps::FovObserverSource> f;
    ASSERT_TRUE(set_param(f.decl, "fov", V{2.5, 3, 3}));
    ASSERT_TRUE(set_param(f.decl, "units", S("cells")));
    EXPECT_FALSE(f.init(&world, &err));
    EXPECT_NE(err.find("not a whole number of cells"), std::string::npos) << err;
  }
  {
    Configured<mppi::maps::FovObserverSource> f;
    EXPECT_FALSE(set_param(f.decl, "fov", V{5, 0, 3}));
    EXPECT_FALSE(set_param(f.decl, "anchor", S("behind")));
    EXPECT_FALSE(f.init(nullptr, &err));
    EXPECT_NE(err.find("add a `world` map source"), std::string::npos) << err;
  }
}

TEST(GridFile, LoadsSavedGridAndChecksDeclarations) {
  Configured<mppi::maps::ForestSource> forest;
  std::string err;
  ASSERT_TRUE(forest.init(nullptr, &err)) << err;
  const std::string path = maps_test::temp_path("forest.mppigrid");
  ASSERT_TRUE(forest.src.grid().save(path, &err)) << err;
  {
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", path));
    ASSERT_TRUE(set_param(gf.decl, "resolution", V{1, 1, 0.2}));
    ASSERT_TRUE(set_param(gf.decl, "outside", S("unknown")));
    ASSERT_TRUE(gf.init(nullptr, &err)) << err;
    VoxelGrid map;
    gf.src.initialize(map);
    EXPECT_EQ(map.geometry(), forest.src.grid().geometry());
    EXPECT_EQ(std::memcmp(map.data(), forest.src.grid().data(), map.cell_count()), 0);
    EXPECT_EQ(map.outside(), Cell::kUnknown);
    // Geometry from the occupied cells: the cylinder at (2, 2) is the box [1.5, 2.5]^2.
    const mppi::WorldGeometry* geo = gf.src.geometry();
    ASSERT_NE(geo, nullptr);
    const double p[3] = {4.0, 2.0, 4.0};
    EXPECT_NEAR(geo->distance(p), 1.5, 1e-6);
    const double q[3] = {2.0, 2.0, 4.1};  // inside: at most the depth within its cell
    EXPECT_LT(geo->distance(q), 0.0);
    EXPECT_TRUE(geo->collides(q, 0.01));
    const double r[3] = {0.0, 0.0, 0.25};
    EXPECT_NEAR(geo->distance(r), 0.25, 1e-9);  // ground
    EXPECT_EQ(geo->primitives().size(), 4300u + 1u);
  }
  {  // a relative path resolves against the config directory
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", S("tests/data/maps/small.mppigrid")));
    ASSERT_TRUE(set_param(gf.decl, "size", std::vector<std::int64_t>{6, 4, 3}));
    ASSERT_TRUE(gf.init(nullptr, &err, nullptr, MPPI_TEST_SOURCE_DIR)) << err;
    EXPECT_EQ(gf.src.grid().count(Cell::kOccupied), 6u);
  }
  {  // declared size mismatch
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", path));
    ASSERT_TRUE(set_param(gf.decl, "size", std::vector<std::int64_t>{40, 40, 43}));
    EXPECT_FALSE(gf.init(nullptr, &err));
    EXPECT_NE(err.find("grid of 43 x 43 x 43 cells does not match the declared size 40 x 40 x 43"), std::string::npos) << err;
    EXPECT_NE(err.find(path), std::string::npos) << err;
  }
  {  // declared resolution mismatch
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", path));
    ASSERT_TRUE(set_param(gf.decl, "resolution", V{1, 1, 0.25}));
    EXPECT_FALSE(gf.init(nullptr, &err));
    EXPECT_NE(err.find("does not match the declared resolution"), std::string::npos) << err;
  }
  {  // resolution <= 0
    Configured<mppi::maps::GridFileSource> gf;
    EXPECT_FALSE(set_param(gf.decl, "resolution", V{1, 0, 0.2}));
    EXPECT_FALSE(set_param(gf.decl, "resolution", V{-1, 1, 0.2}));
  }
  {  // a file that does not parse
    const std::string bad = maps_test::temp_path("bad.mppigrid");
    maps_test::write_file(bad, "MPPIGRID 1 2 2 1 1 1 1 0 0 0\nlayer 0\n..\n.X\n");
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", bad));
    EXPECT_FALSE(gf.init(nullptr, &err));
    EXPECT_NE(err.find(bad + ":4:2: invalid cell 'X'"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
    std::remove(bad.c_str());
  }
  {  // missing file
    Configured<mppi::maps::GridFileSource> gf;
    ASSERT_TRUE(set_param(gf.decl, "path", S("no_such_map.mppigrid")));
    EXPECT_FALSE(gf.init(nullptr, &err, nullptr, "/tmp"));
    EXPECT_NE(err.find("/tmp/no_such_map.mppigrid: cannot open"), std::string::npos) << err;
  }
  std::remove(path.c_str());
}

#ifdef MPPI_MAPS_WITH_OCTOMAP
TEST(GridFile, LoadsOctomap) {
  const std::string committed = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/data/maps/tiny.bt";
  std::string err;
  // Native resolution (0.25 m): 8 x 8 x 4 cells.
  Configured<mppi::maps::GridFileSource> gf;
  ASSERT_TRUE(set_param(gf.decl, "path", committed));
  ASSERT_TRUE(gf.init(nullptr, &err)) << err;
  const VoxelGrid& g = gf.src.grid();
  EXPECT_EQ(g.geometry().size, (std::array<int, 3>{8, 8, 4}));
  EXPECT_NEAR(g.geometry().resolution[0], 0.25, 1e-12);
  EXPECT_NEAR(g.geometry().origin[0], 0.0, 1e-6);
  EXPECT_EQ(g.count(Cell::kOccupied), 16u);   // 2 x 2 pillar, 4 layers
  EXPECT_EQ(g.count(Cell::kFree), 120u);      // lower half minus the pillar
  EXPECT_EQ(g.count(Cell::kUnknown), 120u);   // upper half, unobserved
  EXPECT_EQ(g.at_point(0.7f, 0.7f, 0.9f), Cell::kOccupied);
  EXPECT_EQ(g.at_point(1.7f, 0.2f, 0.2f), Cell::kFree);
  EXPECT_EQ(g.at_point(1.7f, 0.2f, 0.7f), Cell::kUnknown);

  // The committed file is what the generator makes.
  const std::string fresh = maps_test::temp_path("tiny.bt");
  ASSERT_TRUE(maps_test::write_tiny_octree(fresh));
  Configured<mppi::maps::GridFileSource> gf2;
  ASSERT_TRUE(set_param(gf2.decl, "path", fresh));
  ASSERT_TRUE(set_param(gf2.decl, "resolution", V{0.5, 0.5, 0.5}));
  ASSERT_TRUE(set_param(gf2.decl, "unobserved", S("free")));
  ASSERT_TRUE(gf2.init(nullptr, &err)) << err;
  const VoxelGrid& h = gf2.src.grid();
  EXPECT_EQ(h.geometry().size, (std::array<int, 3>{4, 4, 2}));
  EXPECT_EQ(h.count(Cell::kOccupied), 2u);
  EXPECT_EQ(h.count(Cell::kUnknown), 0u);
  EXPECT_EQ(h.at(1, 1, 0), Cell::kOccupied);
  EXPECT_EQ(h.at(1, 1, 1), Cell::kOccupied);

  // Not an octree / garbage after a valid header: one-line error, no crash.
  const std::string bad = maps_test::temp_path("bad.bt");
  maps_test::write_file(bad, "hello\n");
  Configured<mppi::maps::GridFileSource> gf3;
  ASSERT_TRUE(set_param(gf3.decl, "path", bad));
  EXPECT_FALSE(gf3.init(nullptr, &err));
  EXPECT_NE(err.find("not a readable OctoMap binary tree"), std::string::npos) << err;
  const std::string truncated = maps_test::read_file(fresh).substr(0, 80);
  maps_test::write_file(bad, truncated);
  Configured<mppi::maps::GridFileSource> gf4;
  ASSERT_TRUE(set_param(gf4.decl, "path", bad));
  EXPECT_FALSE(gf4.init(nullptr, &err));
  EXPECT_NE(err.find(bad), std::string::npos) << err;
  std::remove(bad.c_str());
  std::remove(fresh.c_str());
}

// A crafted tree (a valid header, then 0xFF bytes: every child an inner node)
// made liboctomap's recursive reader overflow the stack. The stream is checked
// iteratively first: a one-line error naming the file and the byte offset.
TEST(GridFile, OctomapDeeperThan16LevelsIsRefused) {
  const std::string header = "# Octomap OcTree binary file\nid OcTree\nsize 4000000\nres 0.1\ndata\n";
  const std::string bad = maps_test::temp_path("deep.bt");
  maps_test::write_file(bad, header + std::string(1 << 20, '\xFF'));
  Configured<mppi::maps::GridFileSource> gf;
  ASSERT_TRUE(set_param(gf.decl, "path", bad));
  std::string err;
  EXPECT_FALSE(gf.init(nullptr, &err));
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  EXPECT_NE(err.find(bad + ": byte offset 95: a node at depth 16 has children"), std::string::npos) << err;
  EXPECT_NE(err.find("at most 16 levels deep"), std::string::npos) << err;
  // A header's size smaller than the stream: refused as soon as it is exceeded.
  const std::string small_header = "# Octomap OcTree binary file\nid OcTree\nsize 50\nres 0.1\ndata\n";
  std::string e2;
  EXPECT_FALSE(mppi::maps::check_octomap_binary(small_header + std::string(4096, '\xFF'), "x.bt", nullptr, &e2));
  EXPECT_NE(e2.find("more nodes than the header's size 50"), std::string::npos) << e2;
  // One inner child per level: 15 levels of inner nodes are fine, 16 are not.
  auto chain = [](int levels) {
    std::string s;
    for (int i = 0; i < levels; ++i) s += std::string("\x03\x00", 2);  // child 0 is an inner node
    s += std::string("\x01\x00", 2);                                    // its child 0: an occupied leaf
    return s;
  };
  auto with_header = [](const std::string& nodes, std::size_t n) {
    return "# Octomap OcTree binary file\nid OcTree\nsize " + std::to_string(n) + "\nres 0.1\ndata\n" + nodes;
  };
  mppi::maps::OctomapStream ok;
  std::string e3;
  ASSERT_TRUE(mppi::maps::check_octomap_binary(with_header(chain(15), 17), "x.bt", &ok, &e3)) << e3;
  EXPECT_EQ(ok.nodes, 17u);
  EXPECT_FALSE(mppi::maps::check_octomap_binary(with_header(chain(16), 18), "x.bt", nullptr, &e3));
  const std::size_t at = with_header("", 18).size() + 2 * 15;
  EXPECT_NE(e3.find("x.bt: byte offset " + std::to_string(at) + ": a node at depth 16 has children"),
            std::string::npos) << e3;
  // Truncated, trailing bytes, a wrong node count: refused with the offset.
  EXPECT_FALSE(mppi::maps::check_octomap_binary(with_header(chain(3).substr(0, 5), 5), "x.bt", nullptr, &e3));
  EXPECT_NE(e3.find("truncated"), std::string::npos) << e3;
  EXPECT_FALSE(mppi::maps::check_octomap_binary(with_header(chain(3) + "zz", 5), "x.bt", nullptr, &e3));
  EXPECT_NE(e3.find("2 bytes after the end of the tree"), std::string::npos) << e3;
  EXPECT_FALSE(mppi::maps::check_octomap_binary(with_header(chain(3), 6), "x.bt", nullptr, &e3));
  EXPECT_NE(e3.find("the tree has 5 nodes, the header says 6"), std::string::npos) << e3;
  std::remove(bad.c_str());
}

// The committed tree passes the check unchanged: the canonical stream holds
// the file's node bytes.
TEST(GridFile, OctomapCheckKeepsAValidTree) {
  const std::string committed = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/data/maps/tiny.bt";
  const std::string bytes = maps_test::read_file(committed);
  mppi::maps::OctomapStream s;
  std::string err;
  ASSERT_TRUE(mppi::maps::check_octomap_binary(bytes, committed, &s, &err)) << err;
  EXPECT_EQ(s.resolution, 0.25);
  EXPECT_EQ(s.canonical.substr(s.canonical.find("data\n") + 5), bytes.substr(s.data_offset));
}

// Devices and FIFOs are not map files: refused at once (no read of
// /dev/zero until memory runs out, no wait for a FIFO's writer).
TEST(GridFile, OctomapNonRegularFileIsRefused) {
  Configured<mppi::maps::GridFileSource> gf;
  ASSERT_TRUE(set_param(gf.decl, "path", std::string("/dev/zero")));
  ASSERT_TRUE(set_param(gf.decl, "format", std::string("octomap")));
  std::string err;
  EXPECT_FALSE(gf.init(nullptr, &err));
  EXPECT_NE(err.find("/dev/zero: is a character device, not a regular file"), std::string::npos) << err;
  Configured<mppi::maps::GridFileSource> grid;  // the MPPIGRID reader too
  ASSERT_TRUE(set_param(grid.decl, "path", std::string("/dev/zero")));
  EXPECT_FALSE(grid.init(nullptr, &err));
  EXPECT_NE(err.find("/dev/zero: is a character device, not a regular file; give a grid file on disk"),
            std::string::npos) << err;
  const std::string fifo = maps_test::temp_path("fifo.bt");
  std::remove(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Configured<mppi::maps::GridFileSource> gf2;
  ASSERT_TRUE(set_param(gf2.decl, "path", fifo));
  EXPECT_FALSE(gf2.init(nullptr, &err));
  EXPECT_NE(err.find(fifo + ": is a FIFO"), std::string::npos) << err;
  std::remove(fifo.c_str());
}
#endif
