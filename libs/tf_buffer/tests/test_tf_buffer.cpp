// The transform buffer against hand-computed cases: chains, inverse,
// interpolation (slerp), static edges, staleness, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "mppi/tf/tf_buffer.hpp"

using mppi::tf::TfBuffer;
using mppi::tf::TfBufferOptions;
using mppi::tf::Transform;

namespace {
constexpr double kPi = 3.14159265358979323846;

void expect_pose(const Transform& t, double x, double y, double yaw) {
  EXPECT_NEAR(t.translation[0], x, 1e-9);
  EXPECT_NEAR(t.translation[1], y, 1e-9);
  EXPECT_NEAR(t.translation[2], 0.0, 1e-9);
  EXPECT_NEAR(std::remainder(t.yaw() - yaw, 2 * kPi), 0.0, 1e-9);
}
}  // namespace

TEST(TfBuffer, ComposesMapOdomBaseLink) {
  TfBuffer b;
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::planar(1, 2, kPi / 2), true, nullptr));
  ASSERT_TRUE(b.set_transform("odom", "base_link", 5.0, Transform::planar(3, 0, 0), false, nullptr));
  Transform t;
  double stamp = -1;
  std::string why;
  // base_link in map: (3, 0) turned by 90 deg is (0, 3), plus (1, 2).
  ASSERT_TRUE(b.lookup("map", "base_link", 5.0, &t, &why, &stamp)) << why;
  expect_pose(t, 1, 5, kPi / 2);
  EXPECT_EQ(stamp, 5.0);
  // The other way: map's origin seen from base_link.
  ASSERT_TRUE(b.lookup("base_link", "map", 5.0, &t, &why)) << why;
  const auto p = t.apply({1, 5, 0});
  EXPECT_NEAR(p[0], 0, 1e-9);
  EXPECT_NEAR(p[1], 0, 1e-9);
  expect_pose(t * Transform::planar(1, 5, kPi / 2), 0, 0, 0);
  // A leading '/' is dropped as tf2 does; a frame to itself is the identity.
  ASSERT_TRUE(b.lookup("/map", "/odom", 5.0, &t, &why)) << why;
  expect_pose(t, 1, 2, kPi / 2);
  ASSERT_TRUE(b.lookup("odom", "odom", 5.0, &t, &why));
  expect_pose(t, 0, 0, 0);
  EXPECT_EQ(b.parent_of("base_link"), "odom");
  EXPECT_EQ(b.frame_count(), 3u);
}

TEST(TfBuffer, SiblingsMeetBelowTheRoot) {
  TfBuffer b;
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::planar(10, 0, 0), true, nullptr));
  ASSERT_TRUE(b.set_transform("odom", "base_link", 1, Transform::planar(1, 1, kPi), false, nullptr));
  ASSERT_TRUE(b.set_transform("base_link", "laser", 0, Transform::planar(0.5, 0, 0), true, nullptr));
  ASSERT_TRUE(b.set_transform("odom", "other", 1, Transform::planar(0, 1, 0), false, nullptr));
  Transform t;
  std::string why;
  // laser in odom: base (1, 1) facing -x, the laser 0.5 ahead: (0.5, 1), yaw pi.
  ASSERT_TRUE(b.lookup("other", "laser", 1, &t, &why)) << why;
  expect_pose(t, 0.5, 0, kPi);  // minus other's (0, 1)
}

TEST(TfBuffer, InterpolatesWithSlerp) {
  TfBuffer b;
  ASSERT_TRUE(b.set_transform("odom", "base_link", 1.0, Transform::planar(0, 0, 0), false, nullptr));
  ASSERT_TRUE(b.set_transform("odom", "base_link", 3.0, Transform::planar(2, 4, kPi / 2), false, nullptr));
  Transform t;
  std::string why;
  ASSERT_TRUE(b.lookup("odom", "base_link", 2.0, &t, &why)) << why;
  expect_pose(t, 1, 2, kPi / 4);
  EXPECT_NEAR(t.rotation[2], std::sin(kPi / 8), 1e-12);
  EXPECT_NEAR(t.rotation[3], std::cos(kPi / 8), 1e-12);
  ASSERT_TRUE(b.lookup("odom", "base_link", 2.5, &t, &why)) << why;
  expect_pose(t, 1.5, 3, 3 * kPi / 8);
  // Samples arriving out of order are sorted in.
  ASSERT_TRUE(b.set_transform("odom", "base_link", 2.0, Transform::planar(0, 0, 0), false, nullptr));
  ASSERT_TRUE(b.lookup("odom", "base_link", 1.5, &t, &why)) << why;
  expect_pose(t, 0, 0, 0);
}

TEST(TfBuffer, SlerpTakesTheShortWay) {
  // yaw 170 deg to -170 deg: halfway is 180 deg, not 0.
  const auto a = Transform::planar(0, 0, 170 * kPi / 180), c = Transform::planar(0, 0, -170 * kPi / 180);
  const Transform m = mppi::tf::interpolate(a, c, 0.5);
  EXPECT_NEAR(std::fabs(std::remainder(m.yaw() - kPi, 2 * kPi)), 0.0, 1e-9);
}

TEST(TfBuffer, StaleAndTooOldTimesAreRefused) {
  TfBufferOptions o;
  o.tolerance = 0.2;
  o.cache_time = 2.0;
  TfBuffer b(o);
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::planar(0, 0, 0), true, nullptr));
  for (int k = 0; k <= 10; ++k)
    ASSERT_TRUE(b.set_transform("odom", "base_link", k * 0.5, Transform::planar(k, 0, 0), false, nullptr));
  Transform t;
  std::string why;
  // Newest is 5.0: 5.1 is within the tolerance (the newest sample), 5.5 is stale.
  ASSERT_TRUE(b.lookup("map", "base_link", 5.1, &t, &why)) << why;
  expect_pose(t, 10, 0, 0);
  ASSERT_TRUE(b.lookup("map", "base_link", 5.2, &t, &why)) << why;  // exactly the tolerance (in floating point)
  EXPECT_FALSE(b.lookup("map", "base_link", 5.5, &t, &why));
  EXPECT_NE(why.find("odom -> base_link is stale"), std::string::npos) << why;
  EXPECT_NE(why.find("0.500 s older than requested"), std::string::npos) << why;
  // The cache keeps 2 s: samples from 3.0 on; 1.0 is before the buffer.
  EXPECT_FALSE(b.lookup("map", "base_link", 1.0, &t, &why));
  EXPECT_NE(why.find("older than the buffer's oldest sample (3.000 s)"), std::string::npos) << why;
  // A sample older than the cache is refused and counted.
  const auto refused = b.refused();
  EXPECT_FALSE(b.set_transform("odom", "base_link", 2.5, Transform::planar(0, 0, 0), false, &why));
  EXPECT_NE(why.find("older than the buffer"), std::string::npos) << why;
  EXPECT_EQ(b.refused(), refused + 1);
  // Time 0: the newest common time (static edges hold for any time).
  double stamp = 0;
  ASSERT_TRUE(b.lookup("map", "base_link", 0.0, &t, &why, &stamp)) << why;
  EXPECT_EQ(stamp, 5.0);
  expect_pose(t, 10, 0, 0);
}

TEST(TfBuffer, BoundedPerEdgeAndInFrames) {
  TfBufferOptions o;
  o.max_samples_per_edge = 4;
  o.max_frames = 3;
  o.tolerance = 0.0;
  TfBuffer b(o);
  for (int k = 0; k < 10; ++k)
    ASSERT_TRUE(b.set_transform("odom", "base_link", k, Transform::planar(k, 0, 0), false, nullptr));
  Transform t;
  std::string why;
  EXPECT_TRUE(b.lookup("odom", "base_link", 6.0, &t, &why)) << why;
  EXPECT_FALSE(b.lookup("odom", "base_link", 5.0, &t, &why));  // only 6..9 kept
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::identity(), true, nullptr));
  EXPECT_FALSE(b.set_transform("map", "fourth", 0, Transform::identity(), true, &why));
  EXPECT_NE(why.find("max_frames 3"), std::string::npos) << why;
  EXPECT_EQ(b.frame_count(), 3u);
}

TEST(TfBuffer, BadInputIsRefusedWithAReason) {
  TfBuffer b;
  std::string why;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Transform t = Transform::planar(1, 0, 0);
  t.translation[1] = nan;
  EXPECT_FALSE(b.set_transform("odom", "base_link", 1, t, false, &why));
  EXPECT_NE(why.find("NaN or infinite translation"), std::string::npos) << why;
  t = Transform::identity();
  t.rotation[3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(b.set_transform("odom", "base_link", 1, t, false, &why));
  t.rotation = {0, 0, 0, 2.0};
  EXPECT_FALSE(b.set_transform("odom", "base_link", 1, t, false, &why));
  EXPECT_NE(why.find("quaternion norm 2.000"), std::string::npos) << why;
  EXPECT_FALSE(b.set_transform("odom", "base_link", nan, Transform::identity(), false, &why));
  EXPECT_FALSE(b.set_transform("", "base_link", 1, Transform::identity(), false, &why));
  EXPECT_FALSE(b.set_transform("odom", "odom", 1, Transform::identity(), false, &why));
  EXPECT_EQ(b.refused(), 6u);
  EXPECT_EQ(b.frame_count(), 0u);
  // A slightly off quaternion is normalised.
  t.rotation = {0, 0, 0, 1.05};
  ASSERT_TRUE(b.set_transform("odom", "base_link", 1, t, false, &why)) << why;
  Transform r;
  ASSERT_TRUE(b.lookup("odom", "base_link", 1, &r, &why));
  EXPECT_NEAR(r.rotation[3], 1.0, 1e-12);
  // A loop is refused.
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::identity(), true, nullptr));
  EXPECT_FALSE(b.set_transform("base_link", "map", 1, Transform::identity(), false, &why));
  EXPECT_NE(why.find("close a loop"), std::string::npos) << why;
  // Unknown and unconnected frames.
  EXPECT_FALSE(b.lookup("map", "camera", 1, &r, &why));
  EXPECT_NE(why.find("frame 'camera' is unknown"), std::string::npos) << why;
  ASSERT_TRUE(b.set_transform("earth", "moon", 0, Transform::identity(), true, nullptr));
  EXPECT_FALSE(b.lookup("map", "moon", 1, &r, &why));
  EXPECT_NE(why.find("not connected"), std::string::npos) << why;
}

TEST(TfBuffer, ReparentingKeepsOnlyTheNewParent) {
  TfBuffer b;
  ASSERT_TRUE(b.set_transform("odom", "base_link", 1, Transform::planar(1, 0, 0), false, nullptr));
  ASSERT_TRUE(b.set_transform("map", "odom", 0, Transform::planar(0, 5, 0), true, nullptr));
  ASSERT_TRUE(b.set_transform("map", "base_link", 1, Transform::planar(2, 0, 0), false, nullptr));
  EXPECT_EQ(b.parent_of("base_link"), "map");
  Transform t;
  std::string why;
  ASSERT_TRUE(b.lookup("map", "base_link", 1, &t, &why)) << why;
  expect_pose(t, 2, 0, 0);
}
