// The project's Philox4x32-10 stream (mppi/philox.hpp) vs Random123, and the
// quality of its uniforms and normals.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Random123/philox.h>

#include "mppi/philox.hpp"

namespace ph = mppi::philox;

TEST(Philox, MatchesRandom123Philox4x32_10) {
  r123::Philox4x32 g;
  for (std::uint32_t i = 0; i < 20000; ++i) {
    const std::uint32_t ctr[4] = {i, i * 2654435761u, 7u + i % 5, i % 4};
    const std::uint32_t key[2] = {0xdeadbeefu ^ i, i * 40503u};
    std::uint32_t out[4];
    ph::philox4x32_10(ctr, key, out);
    const auto ref = g({{ctr[0], ctr[1], ctr[2], ctr[3]}}, {{key[0], key[1]}});
    for (int m = 0; m < 4; ++m) ASSERT_EQ(out[m], ref[m]) << "counter " << i << " word " << m;
  }
}

TEST(Philox, UniformsAreExactOpenUnitInterval) {
  EXPECT_GT(ph::uniform_from_bits(0u), 0.f);
  EXPECT_LT(ph::uniform_from_bits(0xffffffffu), 1.f);
  EXPECT_EQ(ph::uniform_from_bits(0u), 5.9604644775390625e-08f);
  // the value is ((r >> 9) * 2 + 1) / 2^24 exactly
  for (std::uint32_t r : {1u << 9, 12345678u, 0x80000000u, 0xfffffe00u})
    EXPECT_EQ(static_cast<double>(ph::uniform_from_bits(r)), ((r >> 9) * 2.0 + 1.0) / 16777216.0);
}

TEST(Philox, LogAndSinCosAreAccurate) {
  double max_log = 0, max_sc = 0;
  for (int i = 1; i < 200000; ++i) {
    const float u = static_cast<float>(i) / 200000.f;
    const double l = std::log(static_cast<double>(u));
    max_log = std::max(max_log, std::fabs(ph::log_unit(u) - l));
    float s, c;
    ph::sincos_2pi(u, &s, &c);
    max_sc = std::max(max_sc, std::fabs(s - std::sin(2 * M_PI * u)));
    max_sc = std::max(max_sc, std::fabs(c - std::cos(2 * M_PI * u)));
  }
  EXPECT_LT(max_log, 2e-6);
  EXPECT_LT(max_sc, 3e-7);
}

TEST(Philox, LaneFormEqualsScalarForm) {
  float z[4][32];
  for (std::uint32_t chunk = 0; chunk < 3; ++chunk) {
    ph::normals_lanes<32>(0x123456789abcULL, 42, 96, 17, chunk, z);
    for (int l = 0; l < 32; ++l) {
      float s[4];
      ph::normals4(0x123456789abcULL, 42, 96 + l, 17, chunk, s);
      for (int m = 0; m < 4; ++m) ASSERT_EQ(z[m][l], s[m]) << "lane " << l;
    }
  }
}

TEST(Philox, NormalsHaveUnitMomentsAndDependOnEveryCounter) {
  double s1 = 0, s2 = 0, s4 = 0;
  const int n = 200000;
  float z[4];
  for (int i = 0; i < n / 4; ++i) {
    ph::normals4(7, 3, i, i % 150, 0, z);
    for (float v : z) { s1 += v; s2 += v * v; s4 += double(v) * v * v * v; }
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.015);
  EXPECT_NEAR(s4 / n, 3.0, 0.1);
  float a[4], b[4];
  ph::normals4(1, 2, 3, 4, 0, a);
  const std::uint64_t seeds[] = {2, 1ULL << 33};
  for (std::uint64_t seed : seeds) {
    ph::normals4(seed, 2, 3, 4, 0, b);
    EXPECT_NE(a[0], b[0]);
  }
  ph::normals4(1, 3, 3, 4, 0, b); EXPECT_NE(a[0], b[0]);
  ph::normals4(1, 2, 4, 4, 0, b); EXPECT_NE(a[0], b[0]);
  ph::normals4(1, 2, 3, 5, 0, b); EXPECT_NE(a[0], b[0]);
  ph::normals4(1, 2, 3, 4, 1, b); EXPECT_NE(a[0], b[0]);
}
