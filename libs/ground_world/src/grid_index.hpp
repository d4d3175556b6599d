// Internal helper of libs/ground_world: world coordinate -> cell index
// without undefined behaviour for huge or non-finite values.
#pragma once

#include <cmath>

namespace mppi {
namespace ground_world {

/// floor(v) clamped to [lo, hi] (clamped in double first; NaN gives lo).
inline int floor_clamped(double v, int lo, int hi) {
  const double f = std::floor(v);
  if (!(f >= lo)) return lo;
  if (f > hi) return hi;
  return static_cast<int>(f);
}

}  // namespace ground_world
}  // namespace mppi
