// The `ground_world` and `lidar` map sources: forest determinism and
// keep-out, obstacle files and map_server maps, mission checks, the exact
// geometry through WorldGeometry::planar(), lidar cells on a known world and
// tracked changes, bad parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "common/maps_test_util.hpp"
#include "ground_maps.hpp"
#include "mppi/mission.hpp"
#include "mppi/world/planar.hpp"

using mppi::Cell;
using mppi::InitContext;
using mppi::MissionSpec;
using mppi::ParameterDeclarer;
using mppi::ParamValue;
using mppi::VoxelGrid;
using mppi::maps::GroundWorldSource;
using mppi::maps::LidarSource;
using Params = std::map<std::string, ParamValue>;
using S = std::string;
using V = std::vector<double>;

namespace {

template <class P>
bool configure(P* p, const Params& params, std::string* err) {
  ParameterDeclarer decl;
  p->declare_parameters(decl);
  for (const auto& s : decl.specs()) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = decl.find(k);
    if (!s) {
      *err = "no parameter " + k;
      return false;
    }
    if (!s->IsValid(v, err)) return false;
    s->assign(v);
  }
  return true;
}

MissionSpec mission(double gx = 20.0, double gy = 0.0) {
  MissionSpec m;
  m.start_position = {0.0, 0.0, 0.0};
  m.goals.resize(1);
  m.goals[0].position = {gx, gy, 0.0};
  return m;
}

struct World {
  GroundWorldSource src;
  VoxelGrid grid;
  MissionSpec m = mission();
  std::uint64_t seed = 5;
  bool init(const Params& params, std::string* err, bool with_mission = true) {
    if (!configure(&src, params, err)) return false;
    InitContext ctx;
    ctx.instance = "world";
    ctx.seed = seed;
    ctx.mission = with_mission ? &m : nullptr;
    if (!src.init(ctx, err)) return false;
    src.initialize(grid);
    return true;
  }
};

const char* kBoxWorld =
    "bounds: {min: [-1, -3], max: [9, 3], outside: free}\n"
    "boxes:\n"
    "  - {center: [4, 0], size: [1, 2]}\n"
    "circles:\n"
    "  - {center: [2, 2], radius: 0.4}\n";

}  // namespace

TEST(GroundWorldSource, ForestIsDeterministicPerSeed) {
  const Params p{{"source", S("forest")}, {"area", V{0, -5, 20, 5}}, {"density", 0.1}, {"seed", std::int64_t{-1}}};
  std::string err;
  World a, b, c;
  c.seed = 6;
  ASSERT_TRUE(a.init(p, &err)) << err;
  ASSERT_TRUE(b.init(p, &err)) << err;
  ASSERT_TRUE(c.init(p, &err)) << err;
  EXPECT_EQ(a.src.trees(), 20u);  // round(0.1 * 200 m^2)
  EXPECT_EQ(a.src.world().primitives(), b.src.world().primitives());
  EXPECT_NE(a.src.world().primitives(), c.src.world().primitives());
  EXPECT_EQ(a.grid.count(Cell::kOccupied), b.grid.count(Cell::kOccupied));
  // A fixed seed overrides the run seed.
  World d, e;
  e.seed = 99;
  Params q = p;
  q["seed"] = std::int64_t{11};
  ASSERT_TRUE(d.init(q, &err)) << err;
  ASSERT_TRUE(e.init(q, &err)) << err;
  EXPECT_EQ(d.src.world().primitives(), e.src.world().primitives());
  // One layer, 0.1 m cells by default, the goal and the start inside with the margin.
  EXPECT_EQ(a.grid.nz(), 1);
  EXPECT_DOUBLE_EQ(a.grid.geometry().resolution[0], 0.1);
  EXPECT_TRUE(a.grid.contains_point(20.5, 0.0, 0.0));
  EXPECT_TRUE(a.grid.contains_point(-0.5, 0.0, 0.0));
}

TEST(GroundWorldSource, KeepOutAroundStartAndGoals) {
  std::string err;
  for (std::int64_t seed = 0; seed < 5; ++seed) {
    World w;
    w.m = mission(10.0, 2.0);
    ASSERT_TRUE(w.init({{"area", V{-2, -4, 12, 4}}, {"density", 0.3}, {"radius", V{0.2, 0.4}},
                        {"keep_out", 1.5}, {"seed", seed}},
                       &err))
        << err;
    EXPECT_GT(w.src.trees(), 20u);
    EXPECT_GE(w.src.world().signed_distance({0.0, 0.0}), 1.5 - 1e-9);
    EXPECT_GE(w.src.world().signed_distance({10.0, 2.0}), 1.5 - 1e-9);
  }
}

TEST(GroundWorldSource, ObstacleFileCellsAndExactGeometry) {
  const std::string path = maps_test::temp_path("box_world.yaml");
  maps_test::write_file(path, kBoxWorld);
  World w;
  w.m = mission(8.0, 0.0);
  std::string err;
  ASSERT_TRUE(w.init({{"source", S("file")}, {"file", path}, {"resolution", 0.25}}, &err)) << err;
  EXPECT_EQ(w.src.world().size(), 2u);
  // Bounds [-1, 9] x [-3, 3] plus 1 m of margin at 0.25 m.
  EXPECT_EQ(w.grid.nx(), 48);
  EXPECT_EQ(w.grid.ny(), 32);
  EXPECT_EQ(w.grid.at_point(4.0f, 0.0f, 0.0f), Cell::kOccupied);
  EXPECT_EQ(w.grid.at_point(4.4f, 0.9f, 0.0f), Cell::kOccupied);
  EXPECT_EQ(w.grid.at_point(4.7f, 0.0f, 0.0f), Cell::kFree);
  EXPECT_EQ(w.grid.at_point(2.0f, 2.0f, 0.0f), Cell::kOccupied);
  EXPECT_EQ(w.grid.at_point(1.0f, 0.0f, 0.0f), Cell::kFree);
  // The exact world through the virtual interfaces only.
  const mppi::WorldGeometry* g = w.src.geometry();
  ASSERT_NE(g, nullptr);
  const double p[3] = {1.0, 0.0, 0.0};
  EXPECT_NEAR(g->distance(p), std::sqrt(5.0) - 0.4, 1e-12);  // the circle is nearer than the box
  const mppi::PlanarGeometry* planar = g->planar();
  ASSERT_NE(planar, nullptr);
  EXPECT_NEAR(planar->ray_cast(0.0, 0.0, 1.0, 0.0, 10.0), 3.5, 1e-12);
  EXPECT_TRUE(std::isinf(planar->ray_cast(0.0, 0.0, -1.0, 0.0, 10.0)));
  EXPECT_NEAR(planar->footprint_clearance(2.0, 0.0, 0.0, nullptr, 0, 0.5), 1.0, 1e-12);
  const double rect[8] = {0.6, -0.2, 0.6, 0.2, -0.2, 0.2, -0.2, -0.2};  // 0.8 x 0.4, 0.6 m ahead
  EXPECT_NEAR(planar->footprint_clearance(2.0, 0.0, 0.0, rect, 4, 0.0), 0.9, 1e-12);
  // Turned left: x in [1.8, 2.2], y in [-0.7, 0.1]; the box face at x = 3.5.
  EXPECT_NEAR(planar->footprint_clearance(2.0, -0.5, M_PI / 2, rect, 4, 0.0), 1.3, 1e-9);
  EXPECT_LE(planar->footprint_clearance(3.0, 0.0, 0.0, rect, 4, 0.0), 0.0);
}

TEST(GroundWorldSource, MapServerMapBecomesBoxes) {
  // 6 x 4 pixels at 0.5 m, origin (1, 2): a 2 x 2 block and one pixel occupied (black).
  const std::string pgm = maps_test::temp_path("m.pgm"), yaml = maps_test::temp_path("m.yaml");
  maps_test::write_file(pgm,
                        "P2\n6 4\n255\n"
                        "255 255 255 255 255 0\n"
                        "255 0 0 255 255 255\n"
                        "255 0 0 255 255 255\n"
                        "255 255 255 255 255 255\n");
  maps_test::write_file(yaml, "image: " + pgm +
                                  "\nresolution: 0.5\norigin: [1, 2, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
                                  "free_thresh: 0.196\n");
  World w;
  w.m = mission(3.6, 2.2);
  w.m.start_position = {1.2, 2.2, 0.0};
  std::string err;
  ASSERT_TRUE(w.init({{"source", S("map")}, {"file", yaml}}, &err)) << err;
  EXPECT_EQ(w.src.world().size(), 2u);  // the block is one box
  EXPECT_TRUE(w.src.world().has_index());
  EXPECT_EQ(w.grid.nx(), 6);
  EXPECT_EQ(w.grid.ny(), 4);
  EXPECT_DOUBLE_EQ(w.grid.geometry().origin[0], 1.0);
  EXPECT_EQ(w.grid.count(Cell::kOccupied), 5u);
  // Image row 1-2, columns 1-2 -> cells y 1..2, x 1..2: world [1.5, 2.5] x [2.5, 3.5].
  EXPECT_EQ(w.grid.at_point(2.0f, 3.0f, 0.0f), Cell::kOccupied);
  EXPECT_NEAR(w.src.world().signed_distance({2.0, 3.0}), -0.5, 1e-12);
  EXPECT_NEAR(w.src.world().signed_distance({3.0, 3.0}), 0.5, 1e-12);
  EXPECT_EQ(w.grid.at_point(3.75f, 3.75f, 0.0f), Cell::kOccupied);  // the corner pixel
}

TEST(GroundWorldSource, BadInputIsOneLine) {
  std::string err;
  {
    World w;
    EXPECT_FALSE(w.init({{"source", S("file")}}, &err));
    EXPECT_NE(err.find("file"), std::string::npos) << err;
  }
  {
    World w;
    EXPECT_FALSE(w.init({{"radius", V{0.5, 0.2}}}, &err));
    EXPECT_NE(err.find("radius"), std::string::npos) << err;
  }
  {
    World w;
    EXPECT_FALSE(w.init({{"source", S("file")}, {"file", S("/nonexistent/world.yaml")}}, &err));
    EXPECT_NE(err.find("/nonexistent/world.yaml"), std::string::npos) << err;
  }
  {
    const std::string path = maps_test::temp_path("box_world2.yaml");
    maps_test::write_file(path, kBoxWorld);
    World w;
    w.m = mission(4.0, 0.0);  // the goal inside the box
    EXPECT_FALSE(w.init({{"source", S("file")}, {"file", path}}, &err));
    EXPECT_NE(err.find("goal G1"), std::string::npos) << err;
  }
  {
    World w;  // too dense to place every tree
    EXPECT_FALSE(w.init({{"density", 20.0}, {"radius", V{0.3, 0.4}}}, &err));
    EXPECT_FALSE(err.empty());
  }
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

// ---- lidar ----------------------------------------------------------------

namespace {
struct Lidar {
  World world;
  LidarSource src;
  VoxelGrid map;
  bool init(const Params& params, std::string* err) {
    const std::string path = maps_test::temp_path("lidar_world.yaml");
    maps_test::write_file(path, kBoxWorld);
    world.m = mission(8.0, 0.0);
    if (!world.init({{"source", S("file")}, {"file", path}, {"resolution", 0.25}}, err)) return false;
    if (!configure(&src, params, err)) return false;
    InitContext ctx;
    ctx.instance = "map";
    ctx.world = &world.grid;
    ctx.geometry = world.src.geometry();
    ctx.mission = &world.m;
    if (!src.init(ctx, err)) return false;
    src.initialize(map);
    return true;
  }
  void update(double x, double y, double yaw, double t) {
    mppi::MapUpdateInput in;
    in.time = t;
    in.position = {x, y, 0.0};
    in.yaw = yaw;
    src.update(in, map);
  }
};
}  // namespace

TEST(LidarSource, ObservesCellsOfAKnownWorld) {
  Lidar l;
  std::string err;
  ASSERT_TRUE(l.init({{"beams", std::int64_t{720}}, {"max_range", 6.0}}, &err)) << err;
  EXPECT_EQ(l.map.count(Cell::kUnknown), l.map.cell_count());
  EXPECT_EQ(l.map.geometry().size, l.world.grid.geometry().size);
  l.map.clear_changes();
  l.update(0.1, 0.1, 0.0, 0.0);
  // The beam straight ahead (angle 0: beam beams/2 of a full circle) hits the box face at x = 3.5.
  ASSERT_NEAR(l.src.lidar().beam_angle(360), 0.0, 1e-12);
  EXPECT_NEAR(l.src.ranges()[360], 3.4f, 1e-5f);
  // Between the robot and the box: free; the face cell: occupied; behind the box: unknown.
  EXPECT_EQ(l.map.at_point(2.0f, 0.1f, 0.f), Cell::kFree);
  EXPECT_EQ(l.map.at_point(3.6f, 0.1f, 0.f), Cell::kOccupied);
  EXPECT_EQ(l.map.at_point(5.5f, 0.1f, 0.f), Cell::kUnknown);
  // Every observed cell agrees with the ground truth grid.
  std::size_t known = 0, wrong = 0;
  for (int iy = 0; iy < l.map.ny(); ++iy)
    for (int ix = 0; ix < l.map.nx(); ++ix) {
      const Cell c = l.map.at(ix, iy, 0);
      if (c == Cell::kUnknown) continue;
      ++known;
      if (c != l.world.grid.at(ix, iy, 0)) ++wrong;
    }
  EXPECT_GT(known, 300u);
  EXPECT_LE(wrong, known / 50);  // only cells a beam grazes at an edge
  EXPECT_FALSE(l.map.changes().empty());
  EXPECT_EQ(l.src.scans(), 1u);
}

TEST(LidarSource, TracksChangesAsTheRobotMoves) {
  Lidar l;
  std::string err;
  ASSERT_TRUE(l.init({{"beams", std::int64_t{90}}, {"fov", 1.0}, {"max_range", 3.0}, {"period", 0.5}}, &err)) << err;
  l.update(0.0, -2.0, 0.0, 0.0);
  const std::size_t unknown1 = l.map.count(Cell::kUnknown);
  const auto v1 = l.map.version();
  l.map.clear_changes();
  l.update(0.0, -2.0, 0.0, 0.2);  // within the period: no scan
  EXPECT_EQ(l.src.scans(), 1u);
  EXPECT_EQ(l.map.version(), v1);
  l.update(0.0, -2.0, M_PI / 2, 0.6);  // turned left: new cells
  EXPECT_EQ(l.src.scans(), 2u);
  EXPECT_LT(l.map.count(Cell::kUnknown), unknown1);
  EXPECT_NE(l.map.version(), v1);
  EXPECT_FALSE(l.map.changes().empty());
  // The same scan again changes nothing.
  const auto v2 = l.map.version();
  l.update(0.0, -2.0, M_PI / 2, 1.2);
  EXPECT_EQ(l.map.version(), v2);
}

TEST(LidarSource, NoiseIsSeededAndBounded) {
  Lidar a, b;
  std::string err;
  const Params p{{"beams", std::int64_t{16}}, {"noise", 0.05}, {"seed", std::int64_t{3}}};
  ASSERT_TRUE(a.init(p, &err)) << err;
  ASSERT_TRUE(b.init(p, &err)) << err;
  a.update(0.1, 0.1, 0.0, 0.0);
  b.update(0.1, 0.1, 0.0, 0.0);
  EXPECT_EQ(a.src.ranges(), b.src.ranges());
  ASSERT_NEAR(a.src.lidar().beam_angle(8), 0.0, 1e-12);
  EXPECT_NE(a.src.ranges()[8], 3.4f);
  EXPECT_NEAR(a.src.ranges()[8], 3.4f, 0.3f);
}

TEST(LidarSource, BadInputIsOneLine) {
  std::string err;
  {
    Lidar l;
    EXPECT_FALSE(l.init({{"min_range", 5.0}, {"max_range", 2.0}}, &err));
    EXPECT_NE(err.find("min_range"), std::string::npos) << err;
  }
  {
    LidarSource src;
    ASSERT_TRUE(configure(&src, {}, &err)) << err;
    InitContext ctx;
    ctx.instance = "map";
    EXPECT_FALSE(src.init(ctx, &err));
    EXPECT_NE(err.find("geometry"), std::string::npos) << err;
  }
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

namespace {
/// A world with distance() only: a disc of 0.5 m at (3, 0) (sphere tracing).
class DiscOnly final : public mppi::WorldGeometry {
 public:
  double distance(const double* p) const override { return std::hypot(p[0] - 3.0, p[1]) - 0.5; }
  std::array<double, 6> bounds() const override { return {2.5, -0.5, 0, 3.5, 0.5, 0}; }
};
}  // namespace

TEST(LidarSource, SphereTracesAWorldWithoutPlanarQueries) {
  Lidar l;
  std::string err;
  ASSERT_TRUE(l.init({{"beams", std::int64_t{720}}, {"max_range", 6.0}}, &err)) << err;
  DiscOnly disc;
  LidarSource src;
  ASSERT_TRUE(configure(&src, {{"beams", std::int64_t{720}}, {"max_range", 6.0}}, &err)) << err;
  InitContext ctx;
  ctx.instance = "map";
  ctx.world = &l.world.grid;
  ctx.geometry = &disc;
  ASSERT_TRUE(src.init(ctx, &err)) << err;
  VoxelGrid map;
  src.initialize(map);
  mppi::MapUpdateInput in;
  in.position = {0.0, 0.0, 0.0};
  src.update(in, map);
  EXPECT_NEAR(src.ranges()[360], 2.5f, 1e-3f);
  EXPECT_TRUE(std::isinf(src.ranges()[0]));  // backwards: nothing within 6 m
  EXPECT_EQ(map.at_point(2.55f, 0.05f, 0.f), Cell::kOccupied);
  EXPECT_EQ(map.at_point(1.0f, 0.05f, 0.f), Cell::kFree);
}
