// nln_math.hpp - exp() for the nln sampler, the same float arithmetic on the
// host and on the device (compiled by g++ and by nvcc with --fmad=false), so
// both backends draw bit-identical log-normal factors.
#pragma once

#include <cstdint>

#include "mppi/philox.hpp"

namespace mppi::nln {

/// e^x for x in [-87, 88] (clamped outside): x = n ln2 + r with |r| <= ln2/2
/// (ln2 split in a high part exact in float and a low part), e^r by its
/// Taylor series to r^7 (truncation below 1e-8), times 2^n built in the
/// exponent bits. Relative error below 3e-7; exp_unit(0) == 1 exactly.
MPPI_PHILOX_FN float exp_unit(float x) {
  x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
  const float nf_raw = x * 1.44269504f;
  const float nf = static_cast<float>(static_cast<std::int32_t>(nf_raw + (nf_raw >= 0.f ? 0.5f : -0.5f)));
  const float r = (x - nf * 0.693145752f) - nf * 1.42860677e-06f;
  const float p = 1.0f + r * (1.0f + r * (0.5f + r * (1.66666667e-1f + r * (4.16666667e-2f +
                  r * (8.33333333e-3f + r * (1.38888889e-3f + r * 1.98412698e-4f))))));
  const std::int32_t n = static_cast<std::int32_t>(nf);
  // 2^n in two halves so that n down to -126 - 1 and up to 127 + 1 stay normal floats.
  const std::int32_t n1 = n / 2, n2 = n - n1;
  const float s1 = philox::bits_float(static_cast<std::uint32_t>(n1 + 127) << 23);
  const float s2 = philox::bits_float(static_cast<std::uint32_t>(n2 + 127) << 23);
  return p * s1 * s2;
}

}  // namespace mppi::nln
