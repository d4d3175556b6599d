// Obstacle files: a valid file loads exactly; every bad value is one line with file:line:col.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "mppi/ground_world/obstacle_file.hpp"

namespace gw = mppi::ground_world;

namespace {
std::string parse_error(const std::string& text) {
  gw::World2D w;
  std::string err;
  EXPECT_FALSE(gw::parse_obstacle_file(text, "obs.yaml", &w, &err)) << text;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  return err;
}
}  // namespace

TEST(GroundWorldObstacleFile, LoadsEveryShape) {
  const std::string text =
      "bounds: {min: [-5, -10], max: [45, 10], outside: wall}\n"
      "circles:\n"
      "  - {center: [5, 2], radius: 0.5}\n"
      "  - center: [7, -2]\n"
      "    radius: 1\n"
      "boxes:\n"
      "  - {center: [10, 0], size: [2, 1], yaw: 0.3}\n"
      "  - {center: [12, 0], size: [1, 1]}\n"
      "polygons:\n"
      "  - {points: [[0, 0], [1, 0], [1, 1], [0, 0]]}\n";
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(gw::parse_obstacle_file(text, "obs.yaml", &w, &err)) << err;
  ASSERT_EQ(w.size(), 5u);
  EXPECT_EQ(w.obstacle(0).kind, gw::ObstacleKind::kCircle);
  EXPECT_DOUBLE_EQ(w.obstacle(1).circle.radius, 1.0);
  EXPECT_DOUBLE_EQ(w.obstacle(2).box.yaw, 0.3);
  EXPECT_DOUBLE_EQ(w.obstacle(3).box.yaw, 0.0);
  EXPECT_EQ(w.obstacle(4).vertices.size(), 3u);  // closing point dropped
  EXPECT_TRUE(w.has_bounds());
  EXPECT_EQ(w.outside(), gw::Outside::kWall);
  EXPECT_DOUBLE_EQ(w.rect().max_x, 45.0);
  EXPECT_NEAR(w.signed_distance({5, 3}), 0.5, 1e-12);
}

TEST(GroundWorldObstacleFile, LoadsFromDiskAndForests) {
  const std::string path = std::string(MPPI_TEST_BINARY_DIR) + "/gw_obstacles_test.yaml";
  {
    std::ofstream f(path);
    f << "forests:\n"
         "  - {area: {min: [0, 0], max: [20, 10]}, density: 0.1, radius: [0.2, 0.4], min_gap: 0.5,\n"
         "     seed: 3, keep_out: [{center: [1, 5], radius: 2}]}\n";
  }
  gw::World2D a, b;
  std::string err;
  ASSERT_TRUE(gw::load_obstacle_file(path, &a, &err)) << err;
  ASSERT_TRUE(gw::load_obstacle_file(path, &b, &err)) << err;
  EXPECT_EQ(a.size(), 20u);
  EXPECT_EQ(a.primitives(), b.primitives());
  for (const auto& o : a.obstacles()) EXPECT_GE(std::hypot(o.circle.center.x - 1, o.circle.center.y - 5), 2.0);
  std::remove(path.c_str());
  EXPECT_FALSE(gw::load_obstacle_file(path, &a, &err));
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
  EXPECT_EQ(a.size(), 20u);  // unchanged on failure
}

TEST(GroundWorldObstacleFile, NegativeRadiusAtItsValue) {
  const std::string e = parse_error("circles:\n  - {center: [1, 2], radius: -0.5}\n");
  EXPECT_EQ(e.rfind("obs.yaml:2:30: circle radius must be > 0 [m], got -0.5", 0), 0u) << e;
}

TEST(GroundWorldObstacleFile, UnknownKeySuggestsNearest) {
  std::string e = parse_error("circles:\n  - center: [1, 2]\n    radios: 0.5\n");
  EXPECT_EQ(e, "obs.yaml:3:5: unknown key 'radios' in a circle; did you mean 'radius'?") << e;
  e = parse_error("boxs:\n  - {center: [1, 2], size: [1, 1]}\n");
  EXPECT_EQ(e, "obs.yaml:1:1: unknown key 'boxs' in the obstacle file; did you mean 'boxes'?") << e;
  e = parse_error("boxes:\n  - {center: [1, 2], size: [1, 1], heading: 1}\n");
  EXPECT_NE(e.find("obs.yaml:2:36: unknown key 'heading' in a box"), std::string::npos) << e;
}

TEST(GroundWorldObstacleFile, PolygonErrors) {
  std::string e = parse_error("polygons:\n  - {points: [[0, 0], [1, 0]]}\n");
  EXPECT_EQ(e.rfind("obs.yaml:2:14: a polygon needs at least 3 points, got 2", 0), 0u) << e;
  e = parse_error("polygons:\n  - points:\n      - [0, 0]\n      - [2, 2]\n      - [2, 0]\n      - [0, 2]\n");
  EXPECT_EQ(e.rfind("obs.yaml:3:7: polygon is not simple: edges 0 and 2 cross at (1, 1)", 0), 0u) << e;
  e = parse_error("polygons:\n  - {points: [[0, 0], [1], [0, 1]]}\n");
  EXPECT_EQ(e.rfind("obs.yaml:2:23: polygon point must be a pair [x, y]", 0), 0u) << e;
}

TEST(GroundWorldObstacleFile, NonFiniteAndNonNumbers) {
  std::string e = parse_error("circles:\n  - {center: [.nan, 2], radius: 1}\n");
  EXPECT_EQ(e, "obs.yaml:2:15: circle center x must be a finite number, got '.nan'") << e;
  e = parse_error("boxes:\n  - {center: [0, 0], size: [1, .inf]}\n");
  EXPECT_EQ(e, "obs.yaml:2:32: box size y must be a finite number, got '.inf'") << e;
  e = parse_error("circles:\n  - {center: [0, 0], radius: big}\n");
  EXPECT_EQ(e, "obs.yaml:2:30: circle radius must be a number, got 'big'") << e;
}

TEST(GroundWorldObstacleFile, StructureErrors) {
  std::string e = parse_error("circles:\n  - {center: [0, 0]}\n");
  EXPECT_EQ(e, "obs.yaml:2:5: a circle has no 'radius'; add radius: 0.5") << e;
  e = parse_error("circles:\n  - {center: [0, 0], radius: 1, radius: 2}\n");
  EXPECT_NE(e.find("obs.yaml:2:33: duplicate key 'radius'"), std::string::npos) << e;
  e = parse_error("circles: {center: [0, 0]}\n");
  EXPECT_NE(e.find("obs.yaml:1:10: circles must be a list"), std::string::npos) << e;
  e = parse_error("bounds: {min: [0, 0], max: [10, 10], outside: walls}\n");
  EXPECT_EQ(e, "obs.yaml:1:47: bounds outside must be 'free' or 'wall', got 'walls'; did you mean 'wall'?") << e;
  e = parse_error("bounds: {min: [0, 0], max: [-1, 10]}\n");
  EXPECT_NE(e.find("obs.yaml:1:28: bounds: bounds must have min < max"), std::string::npos) << e;
  e = parse_error("circles:\n  - {center: [0, 0], radius: [1\n");
  EXPECT_EQ(e.rfind("obs.yaml:", 0), 0u) << e;
  e = parse_error("forests:\n  - {area: {min: [0, 0], max: [2, 2]}, density: 50, radius: [0.4, 0.5]}\n");
  EXPECT_NE(e.find("obs.yaml:2:5: forest: placed"), std::string::npos) << e;
  e = parse_error("forests:\n  - {area: {min: [0, 0], max: [2, 2]}, density: 1, seed: -3}\n");
  EXPECT_NE(e.find("obs.yaml:2:58: forest seed must be a whole number"), std::string::npos) << e;
}

TEST(GroundWorldObstacleFile, EmptyFileIsAnEmptyWorld) {
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(gw::parse_obstacle_file("", "e.yaml", &w, &err)) << err;
  EXPECT_EQ(w.size(), 0u);
  EXPECT_FALSE(w.has_bounds());
  ASSERT_TRUE(gw::parse_obstacle_file("circles:\nboxes: []\n", "e.yaml", &w, &err)) << err;
  EXPECT_EQ(w.size(), 0u);
  EXPECT_NE(parse_error("- 1\n").find("obs.yaml:1:1: the obstacle file must be a mapping"), std::string::npos);
}

TEST(GroundWorldObstacleFile, ExamplesLoad) {
  const std::string dir = std::string(MPPI_TEST_SOURCE_DIR) + "/libs/ground_world/examples/";
  for (const auto& [name, trees] : {std::pair<const char*, std::size_t>{"forest_0.1.yaml", 150},
                                    std::pair<const char*, std::size_t>{"forest_0.2.yaml", 300}}) {
    gw::World2D w;
    std::string err;
    ASSERT_TRUE(gw::load_obstacle_file(dir + name, &w, &err)) << err;
    EXPECT_EQ(w.size(), trees) << name;
    EXPECT_TRUE(w.has_index());
    EXPECT_GE(w.signed_distance({0, 0}), 2.5 - 1e-12) << name;  // the start is clear
    EXPECT_GE(w.signed_distance({45, 0}), 2.5 - 1e-12) << name;
  }
  gw::World2D w;
  std::string err;
  ASSERT_TRUE(gw::load_obstacle_file(dir + "obstacles.yaml", &w, &err)) << err;
  EXPECT_EQ(w.size(), 4u + 8u);  // 1 circle, 2 boxes, 1 polygon, 0.2 * 4 * 10 trees
  EXPECT_EQ(w.obstacle(3).kind, gw::ObstacleKind::kPolygon);
}
