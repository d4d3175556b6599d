// mppi/philox.hpp - the project's noise stream, identical on host and device.
//
// Counter-based generator Philox4x32-10 (Salmon et al. 2011, the algorithm of
// Random123's philox4x32). For rollout k, step t and iteration i:
//     counter = {k, t, lo32(i), chunk},  key = {lo32(seed), hi32(seed)}
// Each call yields four 32-bit words r0..r3, turned into four uniforms in
// (0, 1) by uniform_from_bits() (exactly representable floats, so host and
// device agree bit for bit), then into four standard normals by Box-Muller on
// the pairs (u0, u1) and (u2, u3):
//     z0 = sqrt(-2 ln u0) cos(2 pi u1),  z1 = sqrt(-2 ln u0) sin(2 pi u1)
//     z2 = sqrt(-2 ln u2) cos(2 pi u3),  z3 = sqrt(-2 ln u2) sin(2 pi u3)
// Control element j of (k, t) uses chunk j / 4 and normal j % 4.
//
// The transcendental functions are our own branch-free float polynomials
// (log_unit(), sincos_2pi()), written once and compiled by g++ and nvcc alike,
// so the CPU loops vectorise (GCC has no vector logf/sinf without -ffast-math)
// and the device evaluates the same arithmetic. Uniforms are bit-identical on
// CPU and GPU; normals agree to a few ulp (nvcc contracts a*b+c into FMA).
//
// philox4x32_10() is checked against <Random123/philox.h> in the tests.
// normals_lanes<N>() is the host's vectorisable form: N consecutive rollouts
// at once, each round a loop over lanes.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__CUDACC__)
#define MPPI_HD __host__ __device__ __forceinline__
#else
#define MPPI_HD inline
#endif
// The generator's own functions are always inlined on the host too (GCC -O2
// would otherwise call box_muller() per lane and leave the loops scalar).
#if defined(__CUDACC__)
#define MPPI_PHILOX_FN __host__ __device__ __forceinline__
#else
#define MPPI_PHILOX_FN inline __attribute__((always_inline))
#endif

namespace mppi {
namespace philox {

constexpr std::uint32_t kM0 = 0xD2511F53u;
constexpr std::uint32_t kM1 = 0xCD9E8D57u;
constexpr std::uint32_t kW0 = 0x9E3779B9u;
constexpr std::uint32_t kW1 = 0xBB67AE85u;

/// Philox4x32 with 10 rounds: out = philox(ctr, key).
MPPI_PHILOX_FN void philox4x32_10(const std::uint32_t ctr[4], const std::uint32_t key[2],
                           std::uint32_t out[4]) {
  std::uint32_t c0 = ctr[0], c1 = ctr[1], c2 = ctr[2], c3 = ctr[3];
  std::uint32_t k0 = key[0], k1 = key[1];
#if defined(__CUDACC__)
#pragma unroll
#endif
  for (int r = 0; r < 10; ++r) {
    if (r > 0) { k0 += kW0; k1 += kW1; }
    const std::uint64_t p0 = static_cast<std::uint64_t>(kM0) * c0;
    const std::uint64_t p1 = static_cast<std::uint64_t>(kM1) * c2;
    const std::uint32_t hi0 = static_cast<std::uint32_t>(p0 >> 32), lo0 = static_cast<std::uint32_t>(p0);
    const std::uint32_t hi1 = static_cast<std::uint32_t>(p1 >> 32), lo1 = static_cast<std::uint32_t>(p1);
    c0 = hi1 ^ c1 ^ k0;
    c1 = lo1;
    c2 = hi0 ^ c3 ^ k1;
    c3 = lo0;
  }
  out[0] = c0; out[1] = c1; out[2] = c2; out[3] = c3;
}

/// 32 random bits -> uniform in (0, 1): ((r >> 9) * 2 + 1) * 2^-24. Every
/// value is an exact float (23 significant bits), never 0 nor 1.
MPPI_PHILOX_FN float uniform_from_bits(std::uint32_t r) {
  return static_cast<float>(static_cast<std::int32_t>(((r >> 9) << 1) | 1u)) * 5.9604644775390625e-08f;
}

MPPI_PHILOX_FN std::uint32_t float_bits(float f) {
#if defined(__CUDA_ARCH__)
  return __float_as_uint(f);
#else
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
#endif
}
MPPI_PHILOX_FN float bits_float(std::uint32_t u) {
#if defined(__CUDA_ARCH__)
  return __uint_as_float(u);
#else
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
#endif
}

/// Natural logarithm for positive normal floats (here u in (0, 1]): exponent
/// split, mantissa in [sqrt(1/2), sqrt(2)), then log(m) = 2 atanh(s) with
/// s = (m-1)/(m+1) by its odd series to s^9 (absolute error below 2e-7).
MPPI_PHILOX_FN float log_unit(float x) {
  // Branch-free range reduction: adding (1.0f - sqrt(1/2)) in the bit domain
  // carries into the exponent exactly when the mantissa is >= sqrt(1/2), so
  // x = 2^e * m with m in [sqrt(1/2), sqrt(2)).
  const std::uint32_t b = float_bits(x) + (0x3f800000u - 0x3f3504f3u);
  const std::int32_t e = static_cast<std::int32_t>(b >> 23) - 127;
  const float m = bits_float((b & 0x007fffffu) + 0x3f3504f3u);
  const float f = m - 1.0f;
  const float s = f / (2.0f + f);
  const float s2 = s * s;
  const float poly = 2.0f + s2 * (0.666666667f + s2 * (0.4f + s2 * (0.285714286f + s2 * 0.222222222f)));
  return static_cast<float>(e) * 0.693147181f + s * poly;
}

/// sin and cos of 2 pi u for any finite u (used with u in (0, 1)): reduced to
/// a quarter turn r in [-1/8, 1/8] turn, Taylor polynomials in theta = 2 pi r
/// to theta^11 / theta^12 (error below 2e-9 before rounding), quadrant rotated.
MPPI_PHILOX_FN void sincos_2pi(float u, float* s_out, float* c_out) {
  // q = nearest quarter turn, r = remainder in turns, |r| <= 1/8.
  const float q4 = u * 4.0f;
  const float qf = static_cast<float>(static_cast<std::int32_t>(q4 + (q4 >= 0.f ? 0.5f : -0.5f)));
  const std::int32_t q = static_cast<std::int32_t>(qf) & 3;
  const float r = u - qf * 0.25f;
  const float th = r * 6.28318530717958647f;
  const float t2 = th * th;
  const float sn = th * (1.0f + t2 * (-1.66666667e-1f + t2 * (8.33333333e-3f + t2 * (-1.98412698e-4f +
                   t2 * (2.75573192e-6f + t2 * -2.50521084e-8f)))));
  const float cs = 1.0f + t2 * (-0.5f + t2 * (4.16666667e-2f + t2 * (-1.38888889e-3f +
                   t2 * (2.48015873e-5f + t2 * (-2.75573192e-7f + t2 * 2.08767570e-9f)))));
  // rotate by q quarter turns: (s, c) -> q=1: (c, -s); q=2: (-s, -c); q=3: (-c, s)
  const float s_a = (q & 1) ? cs : sn;
  const float c_a = (q & 1) ? sn : cs;
  *s_out = (q & 2) ? -s_a : s_a;
  *c_out = ((q + 1) & 2) ? -c_a : c_a;
}

/// Box-Muller on two uniforms: z0 = rho cos, z1 = rho sin.
MPPI_PHILOX_FN void box_muller(float u0, float u1, float* z0, float* z1) {
  const float rho = std::sqrt(-2.0f * log_unit(u0));
  float s, c;
  sincos_2pi(u1, &s, &c);
  *z0 = rho * c;
  *z1 = rho * s;
}

MPPI_PHILOX_FN void make_key(std::uint64_t seed, std::uint32_t key[2]) {
  key[0] = static_cast<std::uint32_t>(seed);
  key[1] = static_cast<std::uint32_t>(seed >> 32);
}

/// Four standard normals for rollout k, step t, chunk c (elements 4c..4c+3).
MPPI_PHILOX_FN void normals4(std::uint64_t seed, std::uint64_t iteration, std::uint32_t k, std::uint32_t t,
                      std::uint32_t chunk, float z[4]) {
  const std::uint32_t ctr[4] = {k, t, static_cast<std::uint32_t>(iteration), chunk};
  std::uint32_t key[2];
  make_key(seed, key);
  std::uint32_t r[4];
  philox4x32_10(ctr, key, r);
  box_muller(uniform_from_bits(r[0]), uniform_from_bits(r[1]), &z[0], &z[1]);
  box_muller(uniform_from_bits(r[2]), uniform_from_bits(r[3]), &z[2], &z[3]);
}

/// Host, vectorisable: the four normals of chunk `chunk` at step t for the N
/// rollouts k0 .. k0+N-1; z[m][l] is normal m of rollout k0 + l. Same numbers
/// as normals4() (same operations, lane by lane).
template <int N>
inline __attribute__((always_inline)) void normals_lanes(std::uint64_t seed, std::uint64_t iteration, std::uint32_t k0,
                          std::uint32_t t, std::uint32_t chunk, float (*z)[N]) {
  alignas(64) std::uint32_t c0[N], c1[N], c2[N], c3[N];
  for (int l = 0; l < N; ++l) {
    c0[l] = k0 + static_cast<std::uint32_t>(l);
    c1[l] = t;
    c2[l] = static_cast<std::uint32_t>(iteration);
    c3[l] = chunk;
  }
  std::uint32_t k0k = static_cast<std::uint32_t>(seed), k1k = static_cast<std::uint32_t>(seed >> 32);
  for (int r = 0; r < 10; ++r) {
    if (r > 0) { k0k += kW0; k1k += kW1; }
    for (int l = 0; l < N; ++l) {
      const std::uint64_t p0 = static_cast<std::uint64_t>(kM0) * c0[l];
      const std::uint64_t p1 = static_cast<std::uint64_t>(kM1) * c2[l];
      const std::uint32_t n0 = static_cast<std::uint32_t>(p1 >> 32) ^ c1[l] ^ k0k;
      const std::uint32_t n2 = static_cast<std::uint32_t>(p0 >> 32) ^ c3[l] ^ k1k;
      c1[l] = static_cast<std::uint32_t>(p1);
      c3[l] = static_cast<std::uint32_t>(p0);
      c0[l] = n0;
      c2[l] = n2;
    }
  }
  for (int l = 0; l < N; ++l) {
    box_muller(uniform_from_bits(c0[l]), uniform_from_bits(c1[l]), &z[0][l], &z[1][l]);
    box_muller(uniform_from_bits(c2[l]), uniform_from_bits(c3[l]), &z[2][l], &z[3][l]);
  }
}

}  // namespace philox
}  // namespace mppi
