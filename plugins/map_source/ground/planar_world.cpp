// PlanarWorld (planar_world.hpp).
#include "planar_world.hpp"

#include <cmath>
#include <limits>

namespace mppi {
namespace maps {

using ground_world::Footprint;
using ground_world::Pose2;
using ground_world::Vec2;

double PlanarWorld::ray_cast(double x, double y, double dx, double dy, double max_range) const {
  return world_.ray_cast(Vec2{x, y}, Vec2{dx, dy}, max_range).distance;
}

double PlanarWorld::footprint_clearance(double x, double y, double yaw, const double* vertices, int n,
                                        double radius) const {
  const Pose2 pose{x, y, yaw};
  if (n <= 0) {
    const Footprint fp = Footprint::circle(radius);  // a circle holds no vertices: no allocation
    return world_.clearance(fp, pose).distance;
  }
  // The last polygon seen by this thread, rebuilt only when it changes.
  thread_local Footprint cached;
  thread_local std::vector<double> key;
  bool same = static_cast<int>(key.size()) == 2 * n;
  for (int i = 0; same && i < 2 * n; ++i) same = key[static_cast<std::size_t>(i)] == vertices[i];
  if (!same) {
    std::vector<Vec2> pts(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pts[static_cast<std::size_t>(i)] = {vertices[2 * i], vertices[2 * i + 1]};
    Footprint fp;
    if (!Footprint::polygon(pts, &fp, nullptr)) return -std::numeric_limits<double>::infinity();
    cached = fp;
    key.assign(vertices, vertices + 2 * n);
  }
  return world_.clearance(cached, pose).distance;
}

}  // namespace maps
}  // namespace mppi
