// Shape primitives of mppi/ground_world/shapes.hpp against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mppi/ground_world/shapes.hpp"

namespace gw = mppi::ground_world;
using gw::Vec2;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

TEST(GroundWorldShapes, SimplePolygonsAccepted) {
  const std::vector<Vec2> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<Vec2> cw = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  const std::vector<Vec2> ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};  // non-convex
  std::string why;
  EXPECT_TRUE(gw::polygon_is_simple(square.data(), square.size(), &why)) << why;
  EXPECT_TRUE(gw::polygon_is_simple(cw.data(), cw.size(), &why)) << why;
  EXPECT_TRUE(gw::polygon_is_simple(ell.data(), ell.size(), &why)) << why;
  EXPECT_DOUBLE_EQ(gw::polygon_signed_area(square.data(), 4), 1.0);
  EXPECT_DOUBLE_EQ(gw::polygon_signed_area(cw.data(), 4), -1.0);
  EXPECT_DOUBLE_EQ(gw::polygon_signed_area(ell.data(), ell.size()), 3.0);
}

TEST(GroundWorldShapes, NonSimplePolygonsRejectedWithReason) {
  std::string why;
  const std::vector<Vec2> bowtie = {{0, 0}, {2, 2}, {2, 0}, {0, 2}};
  EXPECT_FALSE(gw::polygon_is_simple(bowtie.data(), bowtie.size(), &why));
  EXPECT_NE(why.find("edges 0 and 2 cross at (1, 1)"), std::string::npos) << why;

  const std::vector<Vec2> two = {{0, 0}, {1, 0}};
  EXPECT_FALSE(gw::polygon_is_simple(two.data(), two.size(), &why));
  EXPECT_NE(why.find("at least 3 points"), std::string::npos) << why;

  const std::vector<Vec2> repeated = {{0, 0}, {1, 0}, {1, 0}, {0, 1}};
  EXPECT_FALSE(gw::polygon_is_simple(repeated.data(), repeated.size(), &why));
  EXPECT_NE(why.find("points 1 and 2 are equal"), std::string::npos) << why;

  const std::vector<Vec2> collinear = {{0, 0}, {1, 0}, {2, 0}};
  EXPECT_FALSE(gw::polygon_is_simple(collinear.data(), collinear.size(), &why));

  // A vertex touching a non-neighbouring edge.
  const std::vector<Vec2> touch = {{0, 0}, {4, 0}, {4, 4}, {2, 0}, {0, 4}};
  EXPECT_FALSE(gw::polygon_is_simple(touch.data(), touch.size(), &why));

  // A spike folding back along its neighbour.
  const std::vector<Vec2> spike = {{0, 0}, {2, 0}, {1, 0}, {1, 1}};
  EXPECT_FALSE(gw::polygon_is_simple(spike.data(), spike.size(), &why));

  const std::vector<Vec2> nan = {{0, 0}, {1, std::nan("")}, {0, 1}};
  EXPECT_FALSE(gw::polygon_is_simple(nan.data(), nan.size(), &why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
}

TEST(GroundWorldShapes, PolygonSignedDistanceClosedForm) {
  const std::vector<Vec2> sq = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(sq.data(), 4, {1, 1}), -1.0);
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(sq.data(), 4, {1, 0.25}), -0.25);
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(sq.data(), 4, {5, 1}), 3.0);
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(sq.data(), 4, {5, 6}), 5.0);  // corner (2, 2): 3-4-5
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(sq.data(), 4, {2, 1}), 0.0);
  EXPECT_TRUE(gw::point_in_polygon(sq.data(), 4, {2, 1}));  // boundary is inside
  EXPECT_FALSE(gw::point_in_polygon(sq.data(), 4, {2.0001, 1}));
  // Non-convex L: the notch at (1.5, 1.5) is outside, 0.5 from both inner edges.
  const std::vector<Vec2> ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  EXPECT_FALSE(gw::point_in_polygon(ell.data(), ell.size(), {1.5, 1.5}));
  EXPECT_DOUBLE_EQ(gw::polygon_signed_distance(ell.data(), ell.size(), {1.5, 1.5}), 0.5);
}

TEST(GroundWorldShapes, RayCastsClosedForm) {
  // Circle of radius 1 at (5, 0), ray from the origin along +x: hit at 4.
  const gw::Circle c{{5, 0}, 1};
  EXPECT_DOUBLE_EQ(gw::ray_circle({0, 0}, {1, 0}, c), 4.0);
  EXPECT_EQ(gw::ray_circle({0, 0}, {-1, 0}, c), kInf);
  EXPECT_EQ(gw::ray_circle({0, 0}, {0, 1}, c), kInf);
  EXPECT_DOUBLE_EQ(gw::ray_circle({5, 0.5}, {1, 0}, c), 0.0);  // inside
  // Offset ray y = 0.6: hit at x = 5 - sqrt(1 - 0.36) = 4.2.
  EXPECT_NEAR(gw::ray_circle({0, 0.6}, {1, 0}, c), 4.2, 1e-12);
  // Tangent ray y = 1 touches at x = 5.
  EXPECT_NEAR(gw::ray_circle({0, 1}, {1, 0}, c), 5.0, 1e-12);

  // Segment x = 3, y in [-1, 1].
  EXPECT_DOUBLE_EQ(gw::ray_segment({0, 0}, {1, 0}, {3, -1}, {3, 1}), 3.0);
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(gw::ray_segment({0, 0}, {s, s}, {3, -1}, {3, 5}), 3.0 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(gw::ray_segment({0, 0}, {s, s}, {3, -1}, {3, 1}), kInf);  // passes above the end
  EXPECT_EQ(gw::ray_segment({0, 0}, {-1, 0}, {3, -1}, {3, 1}), kInf);  // behind
  // Along a collinear segment: the nearer end.
  EXPECT_DOUBLE_EQ(gw::ray_segment({0, 0}, {1, 0}, {2, 0}, {4, 0}), 2.0);
}

TEST(GroundWorldShapes, SegmentDistancesAndOverlapArea) {
  EXPECT_DOUBLE_EQ(gw::point_segment_distance({0, 1}, {-1, 0}, {1, 0}), 1.0);
  EXPECT_DOUBLE_EQ(gw::point_segment_distance({4, 4}, {-1, 0}, {1, 0}), 5.0);
  EXPECT_DOUBLE_EQ(gw::segment_segment_distance({0, 0}, {1, 0}, {0, 2}, {1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(gw::segment_segment_distance({0, -1}, {0, 1}, {-1, 0}, {1, 0}), 0.0);
  EXPECT_TRUE(gw::segments_intersect({0, 0}, {1, 0}, {1, 0}, {2, 5}));  // shared end point
  EXPECT_FALSE(gw::segments_intersect({0, 0}, {1, 0}, {2, 0}, {3, 0}));  // collinear, apart

  gw::ClipScratch scratch;
  const std::vector<Vec2> tri = {{0, 0}, {2, 0}, {0, 2}};
  EXPECT_NEAR(gw::polygon_rect_overlap_area(tri.data(), 3, 0, 0, 1, 1, &scratch), 1.0, 1e-15);
  EXPECT_NEAR(gw::polygon_rect_overlap_area(tri.data(), 3, 1, 1, 2, 2, &scratch), 0.0, 1e-15);
  EXPECT_NEAR(gw::polygon_rect_overlap_area(tri.data(), 3, 0.5, 0.5, 1.5, 1.5, &scratch), 0.5, 1e-15);
  const std::vector<Vec2> ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  EXPECT_NEAR(gw::polygon_rect_overlap_area(ell.data(), ell.size(), -5, -5, 5, 5, &scratch), 3.0, 1e-15);
  EXPECT_NEAR(gw::polygon_rect_overlap_area(ell.data(), ell.size(), 0.5, 0.5, 1.5, 1.5, &scratch), 0.75, 1e-15);
}

TEST(GroundWorldShapes, BoxCornersCounterClockwise) {
  const gw::Box b{{1, 2}, {4, 2}, M_PI / 2};
  const auto c = gw::box_corners(b);
  EXPECT_NEAR(c[0].x, 2.0, 1e-12);  // (-2, -1) rotated a quarter turn: (1, -2)
  EXPECT_NEAR(c[0].y, 0.0, 1e-12);
  EXPECT_NEAR(gw::polygon_signed_area(c.data(), 4), 8.0, 1e-12);
}
