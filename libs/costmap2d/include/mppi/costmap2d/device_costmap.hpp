// mppi/costmap2d/device_costmap.hpp - a costmap view for host and device code.
//
// A plain struct (trivially copyable, no constructors) that a CUDA kernel can
// take by value: `cells` points to nx * ny row-major cells (index iy * nx + ix,
// row 0 at the minimum y) in whatever memory the caller's code runs on. The
// lookups are MPPI_HD, so the same header serves .cpp and .cu files.
// Coordinates are float (as the rollouts'): a float has about 1 mm resolution
// at 10 km, so maps far from the world origin lose precision.
#pragma once

#include <cstdint>

#include "mppi/costmap2d/cost_values.hpp"

// Same definition as mppi/philox.hpp and mppi/quadrotor/model.hpp (identical
// redefinitions are legal). MPPI_HD implies inline.
#ifndef MPPI_HD
#if defined(__CUDACC__)
#define MPPI_HD __host__ __device__ __forceinline__
#else
#define MPPI_HD inline
#endif
#endif

namespace mppi {
namespace costmap2d {

struct DeviceCostmapView {
  const std::uint8_t* cells;  ///< nx * ny cells, index iy * nx + ix
  int nx, ny;                 ///< size in cells
  float origin_x, origin_y;   ///< world position of the min corner of cell (0, 0) [m]
  float inv_resolution;       ///< 1 / cell edge [1/m]
  std::uint8_t outside;       ///< value of points off the map
};

/// Value of the cell containing (x, y) (Nav2's critics: the cell's value at
/// the point); `outside` off the map, for NaN and for infinities.
MPPI_HD std::uint8_t cost_at(const DeviceCostmapView& m, float x, float y) {
  const float fx = (x - m.origin_x) * m.inv_resolution;
  const float fy = (y - m.origin_y) * m.inv_resolution;
  // Bounds in float first: converting a huge or NaN value to int is undefined.
  if (!(fx >= 0.f && fy >= 0.f && fx < static_cast<float>(m.nx) && fy < static_cast<float>(m.ny)))
    return m.outside;
  int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  if (ix >= m.nx) ix = m.nx - 1;  // fx rounded up to nx in float
  if (iy >= m.ny) iy = m.ny - 1;
  return m.cells[iy * m.nx + ix];
}

/// Value of cell (ix, iy) as a float, `outside` off the map.
MPPI_HD float cell_or_outside(const DeviceCostmapView& m, int ix, int iy) {
  return (ix >= 0 && iy >= 0 && ix < m.nx && iy < m.ny)
             ? static_cast<float>(m.cells[iy * m.nx + ix])
             : static_cast<float>(m.outside);
}

/// Bilinear interpolation between the four cell centres around (x, y), as a
/// float in [0, 255]. Neighbours off the map take `outside`. Meant for graded
/// costs: a mix of 254/255 with free cells is not a cost meaning of its own, so
/// callers that need collision semantics use cost_at().
MPPI_HD float cost_bilinear(const DeviceCostmapView& m, float x, float y) {
  const float fx = (x - m.origin_x) * m.inv_resolution - 0.5f;
  const float fy = (y - m.origin_y) * m.inv_resolution - 0.5f;
  if (!(fx > -1.f && fy > -1.f && fx < static_cast<float>(m.nx) && fy < static_cast<float>(m.ny)))
    return static_cast<float>(m.outside);
  const float flx = fx < 0.f ? -1.f : static_cast<float>(static_cast<int>(fx));
  const float fly = fy < 0.f ? -1.f : static_cast<float>(static_cast<int>(fy));
  const int x0 = static_cast<int>(flx), y0 = static_cast<int>(fly);
  const float tx = fx - flx, ty = fy - fly;
  const float c00 = cell_or_outside(m, x0, y0), c10 = cell_or_outside(m, x0 + 1, y0);
  const float c01 = cell_or_outside(m, x0, y0 + 1), c11 = cell_or_outside(m, x0 + 1, y0 + 1);
  return (c00 * (1.f - tx) + c10 * tx) * (1.f - ty) + (c01 * (1.f - tx) + c11 * tx) * ty;
}

}  // namespace costmap2d
}  // namespace mppi
