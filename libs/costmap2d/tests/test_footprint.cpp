// Footprint validation, Nav2's radii and footprint/circle costs.
#include <gtest/gtest.h>

#include <cmath>

#include "mppi/costmap2d/footprint.hpp"

using namespace mppi::costmap2d;

namespace {
Costmap2D map20() {
  CostmapGeometry g;
  g.nx = 20;
  g.ny = 20;
  g.resolution = 0.1;
  g.origin_x = 0.0;
  g.origin_y = 0.0;
  return Costmap2D(g, FREE_SPACE);
}
}  // namespace

TEST(Footprint, ValidationNamesTheProblem) {
  std::string err;
  EXPECT_TRUE(validate_footprint({{0.5, 0.3}, {0.5, -0.3}, {-0.5, -0.3}, {-0.5, 0.3}}, &err)) << err;
  EXPECT_FALSE(validate_footprint({{0, 0}, {1, 0}}, &err));
  EXPECT_NE(err.find("2 points"), std::string::npos) << err;
  EXPECT_FALSE(validate_footprint({{0, 0}, {1, std::nan("")}, {0, 1}}, &err));
  EXPECT_NE(err.find("point 1"), std::string::npos) << err;
  // Bow tie: edges 0 (v0-v1) and 2 (v2-v3) cross at (0.5, 0.5).
  EXPECT_FALSE(validate_footprint({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, &err));
  EXPECT_NE(err.find("edges 0 (v0-v1) and 2 (v2-v3) intersect at (0.5, 0.5)"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  // A vertex touching a non-adjacent edge.
  EXPECT_FALSE(validate_footprint({{0, 0}, {2, 0}, {2, 2}, {1, 0}, {0, 2}}, &err));
  EXPECT_NE(err.find("intersect"), std::string::npos) << err;
  EXPECT_FALSE(validate_footprint({{0, 0}, {1, 0}, {1, 0}, {0, 1}}, &err));
  EXPECT_NE(err.find("zero length"), std::string::npos) << err;
  EXPECT_FALSE(validate_footprint({{0, 0}, {1, 0}, {2, 0}}, &err));
  EXPECT_FALSE(err.empty());
  // Folding back along an edge.
  EXPECT_FALSE(validate_footprint({{0, 0}, {2, 0}, {1, 0}, {1, 1}}, &err));
  EXPECT_NE(err.find("edges"), std::string::npos) << err;
}

TEST(Footprint, ParseNav2String) {
  Polygon fp;
  std::string err;
  ASSERT_TRUE(parse_footprint("[[0.5, 0.3], [0.5, -0.3], [-0.5, -0.3], [-0.5, 0.3]]", &fp, &err)) << err;
  ASSERT_EQ(fp.size(), 4u);
  EXPECT_DOUBLE_EQ(fp[1].y, -0.3);
  EXPECT_FALSE(parse_footprint("[[0.5, 0.3], [0.5 -0.3]]", &fp, &err));
  EXPECT_NE(err.find("column"), std::string::npos) << err;
  EXPECT_FALSE(parse_footprint("[[0, 0], [1, 1], [1, 0], [0, 1]]", &fp, &err));
  EXPECT_NE(err.find("intersect"), std::string::npos) << err;
}

TEST(Footprint, RadiiAsNav2) {
  double ins, circ;
  footprint_radii({{0.5, 0.3}, {0.5, -0.3}, {-0.5, -0.3}, {-0.5, 0.3}}, &ins, &circ);
  EXPECT_DOUBLE_EQ(ins, 0.3);
  EXPECT_DOUBLE_EQ(circ, std::hypot(0.5, 0.3));
  // Off-centre triangle: nearest edge / farthest vertex.
  footprint_radii({{1.0, 0.0}, {-0.5, 1.0}, {-0.5, -1.0}}, &ins, &circ);
  EXPECT_NEAR(ins, 0.5, 1e-12);
  EXPECT_NEAR(circ, std::hypot(0.5, 1.0), 1e-12);
}

TEST(Footprint, CostIsTheMaxAlongTheEdges) {
  Costmap2D m = map20();
  const Polygon fp = {{0.3, 0.2}, {0.3, -0.2}, {-0.3, -0.2}, {-0.3, 0.2}};
  Polygon scratch;
  EXPECT_EQ(footprint_cost_at(m, fp, 1.0, 1.0, 0.0, &scratch), FREE_SPACE);
  // A cell inside the footprint is not visited (Nav2's checker walks the edges).
  m.set(10, 10, 200);
  EXPECT_EQ(footprint_cost_at(m, fp, 1.0, 1.0, 0.0, &scratch), FREE_SPACE);
  // A cell on the front edge (x = 1.3 -> column 13) is.
  m.set(13, 11, 120);
  EXPECT_EQ(footprint_cost_at(m, fp, 1.0, 1.0, 0.0, &scratch), 120);
  m.set(13, 9, LETHAL_OBSTACLE);
  EXPECT_EQ(footprint_cost_at(m, fp, 1.0, 1.0, 0.0, &scratch), LETHAL_OBSTACLE);
  // Rotated by 90 degrees the front edge is at y = 1.3 (row 13): clear of both.
  EXPECT_EQ(footprint_cost_at(m, fp, 1.0, 1.0, M_PI / 2, &scratch), FREE_SPACE);
  // A vertex off the map is lethal.
  EXPECT_EQ(footprint_cost_at(m, fp, 0.1, 1.0, 0.0, &scratch), LETHAL_OBSTACLE);
  // Reference: the max over the cells of every edge's Bresenham line.
  Costmap2D r = map20();
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) r.set(x, y, static_cast<std::uint8_t>((x * 7 + y * 13) % 200));
  Polygon w;
  transform_footprint(fp, 1.03, 0.97, 0.4, &w);
  std::uint8_t want = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    int x0, y0, x1, y1;
    ASSERT_TRUE(r.world_to_map(w[i].x, w[i].y, &x0, &y0));
    ASSERT_TRUE(r.world_to_map(w[(i + 1) % w.size()].x, w[(i + 1) % w.size()].y, &x1, &y1));
    for_each_line_cell(x0, y0, x1, y1, [&](int x, int y) {
      want = std::max(want, r.at(x, y));
      return true;
    });
  }
  EXPECT_EQ(footprint_cost(r, w), want);
  EXPECT_GT(want, 0);
}

TEST(Footprint, LineCellsAreConnectedAndIncludeTheEnds) {
  for (auto [x1, y1] : std::vector<std::pair<int, int>>{{7, 3}, {-4, 9}, {0, -5}, {6, 6}, {-8, -1}}) {
    int px = 0, py = 0, n = 0;
    bool ok = true;
    for_each_line_cell(0, 0, x1, y1, [&](int x, int y) {
      if (n++ > 0) ok &= std::abs(x - px) <= 1 && std::abs(y - py) <= 1 && (x != px || y != py);
      px = x;
      py = y;
      return true;
    });
    EXPECT_TRUE(ok);
    EXPECT_EQ(px, x1);
    EXPECT_EQ(py, y1);
    EXPECT_EQ(n, std::max(std::abs(x1), std::abs(y1)) + 1);
  }
}

TEST(Footprint, CircleCost) {
  Costmap2D m = map20();
  EXPECT_EQ(circle_cost(m, 1.0, 1.0, 0.3), FREE_SPACE);
  m.set(13, 10, 99);  // centre (1.35, 1.05): 0.354 m from (1.0, 1.0)
  EXPECT_EQ(circle_cost(m, 1.0, 1.0, 0.3), FREE_SPACE);
  EXPECT_EQ(circle_cost(m, 1.0, 1.0, 0.36), 99);
  m.set(8, 8, LETHAL_OBSTACLE);  // centre (0.85, 0.85): 0.212 m
  EXPECT_EQ(circle_cost(m, 1.0, 1.0, 0.3), LETHAL_OBSTACLE);
  EXPECT_EQ(circle_cost(m, 1.0, 1.0, 0.2), FREE_SPACE);
  EXPECT_EQ(circle_cost(m, -1.0, 1.0, 0.2), LETHAL_OBSTACLE);  // off the map
  EXPECT_EQ(circle_cost(m, 0.85, 0.85, 0.0), LETHAL_OBSTACLE);
}
