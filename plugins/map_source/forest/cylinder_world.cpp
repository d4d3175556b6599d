#include "cylinder_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace mppi {
namespace maps {

double Cylinder::distance(const double* p) const {
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const double dr = std::hypot(p[u] - a[u], p[v] - a[v]) - radius;
  const double da = std::max(a[axis] - p[axis], p[axis] - b[axis]);
  if (dr > 0.0 && da > 0.0) return std::hypot(dr, da);  // beyond a rim edge
  return std::max(dr, da);                              // nearest face (negative inside)
}

double CylinderWorld::obstacle_distance(const double* p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& c : cylinders_) d = std::min(d, c.distance(p));
  return d;
}

double CylinderWorld::distance(const double* p) const {
  return std::min(obstacle_distance(p), p[2] - ground_);
}

std::vector<std::string> CylinderWorld::primitives() const {
  std::vector<std::string> out;
  out.reserve(cylinders_.size() + 1);
  for (const auto& c : cylinders_)
    out.push_back(fmt::format("cylinder {:g} {:g} {:g} {:g} {:g} {:g} {:g}", c.a[0], c.a[1], c.a[2],
                              c.b[0], c.b[1], c.b[2], c.radius));
  out.push_back(fmt::format("ground {:g}", ground_));
  return out;
}

void CylinderWorld::rasterize(VoxelGrid& grid, double inflation) const {
  const GridGeometry& g = grid.geometry();
  auto cell_range = [&](int i, double lo, double hi, int* first, int* last) {
    const double f0 = std::floor((lo - g.origin[i]) / g.resolution[i]);
    const double f1 = std::floor((hi - g.origin[i]) / g.resolution[i]);
    *first = static_cast<int>(std::max(0.0, f0));
    *last = static_cast<int>(std::min(static_cast<double>(g.size[i] - 1), f1));
    return *first <= *last;
  };
  for (const auto& c : cylinders_) {
    const double re = c.radius + inflation;
    const int u = (c.axis + 1) % 3, v = (c.axis + 2) % 3;
    int lo[3], hi[3];
    bool any = true;
    for (int i = 0; i < 3; ++i) {
      const double l = (i == c.axis) ? c.a[i] - inflation : c.a[i] - re;
      const double h = (i == c.axis) ? c.b[i] + inflation : c.a[i] + re;
      any = any && cell_range(i, l, h, &lo[i], &hi[i]);
    }
    if (!any) continue;
    int idx[3];
    for (idx[2] = lo[2]; idx[2] <= hi[2]; ++idx[2])
      for (idx[1] = lo[1]; idx[1] <= hi[1]; ++idx[1])
        for (idx[0] = lo[0]; idx[0] <= hi[0]; ++idx[0]) {
          // Distance from the axis to the cell's cross-section rectangle.
          double d2 = 0.0;
          for (int k : {u, v}) {
            const double cmin = g.origin[k] + idx[k] * g.resolution[k];
            const double cmax = cmin + g.resolution[k];
            const double q = std::clamp(c.a[k], cmin, cmax);
            d2 += (q - c.a[k]) * (q - c.a[k]);
          }
          if (d2 < re * re) grid.set(idx[0], idx[1], idx[2], Cell::kOccupied);
        }
  }
}

}  // namespace maps
}  // namespace mppi
