// mppi/costmap2d/costmap2d.hpp - a 2D grid of uint8 costs with Nav2's value
// meaning (cost_values.hpp).
//
// Geometry: nx * ny square cells of edge `resolution` [m]; (origin_x, origin_y)
// is the world position of the min corner of cell (0, 0). Storage is row-major
// from the minimum y: index = iy * nx + ix. Cell (ix, iy) spans
// [origin_x + ix * res, origin_x + (ix + 1) * res) in x, likewise in y.
//
// Change tracking: writers record the rectangular windows they changed so that
// a device copy or the inflation can be refreshed incrementally. The window
// list has a fixed capacity (kMaxDirtyWindows): recording never allocates; past
// the capacity the windows collapse into their bounding box.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/cost_values.hpp"
#include "mppi/costmap2d/device_costmap.hpp"

namespace mppi {
namespace costmap2d {

/// Cells [x0, x1) x [y0, y1) (half-open). Empty when x0 >= x1 or y0 >= y1.
struct Window {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  std::size_t area() const {
    return empty() ? 0 : static_cast<std::size_t>(x1 - x0) * static_cast<std::size_t>(y1 - y0);
  }
  /// Grown by `r` cells on every side (not clipped).
  Window grown(int r) const { return {x0 - r, y0 - r, x1 + r, y1 + r}; }
  /// Intersection with [0, nx) x [0, ny).
  Window clipped(int nx, int ny) const;
  /// Smallest window holding both (an empty operand is ignored).
  Window united(const Window& o) const;
  bool operator==(const Window& o) const {
    return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
  }
};

struct CostmapGeometry {
  /// Bounds accepted by IsValid().
  static constexpr std::size_t kMaxCells = std::size_t{1} << 28;
  static constexpr double kMaxCoordinate = 1e7;
  static constexpr double kMinResolution = 1e-6;
  int nx = 0, ny = 0;       ///< size in cells
  double resolution = 0.05;  ///< cell edge [m]
  double origin_x = 0.0;    ///< world x of the min corner of cell (0, 0) [m]
  double origin_y = 0.0;    ///< world y of the min corner of cell (0, 0) [m]
  /// Checks sizes > 0, at most kMaxCells cells, resolution in
  /// [kMinResolution, kMaxCoordinate], finite |origin| <= kMaxCoordinate.
  bool IsValid(std::string* error) const;
  bool operator==(const CostmapGeometry& o) const {
    return nx == o.nx && ny == o.ny && resolution == o.resolution && origin_x == o.origin_x &&
           origin_y == o.origin_y;
  }
  bool operator!=(const CostmapGeometry& o) const { return !(*this == o); }
};

class Costmap2D {
 public:
  static constexpr std::size_t kMaxDirtyWindows = 64;

  Costmap2D() = default;
  /// Invalid geometry throws std::invalid_argument with IsValid()'s reason.
  Costmap2D(const CostmapGeometry& g, std::uint8_t fill);
  /// Takes geometry g, every cell `fill`, the whole map dirty. Invalid geometry
  /// throws std::invalid_argument.
  void reset(const CostmapGeometry& g, std::uint8_t fill);

  const CostmapGeometry& geometry() const { return geom_; }
  int nx() const { return geom_.nx; }
  int ny() const { return geom_.ny; }
  double resolution() const { return geom_.resolution; }
  double origin_x() const { return geom_.origin_x; }
  double origin_y() const { return geom_.origin_y; }
  std::size_t cell_count() const { return cells_.size(); }
  Window full_window() const { return {0, 0, geom_.nx, geom_.ny}; }

  /// Value of lookups off the map (default LETHAL_OBSTACLE).
  std::uint8_t outside() const { return outside_; }
  void set_outside(std::uint8_t v) { outside_ = v; }

  std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(geom_.nx) +
           static_cast<std::size_t>(ix);
  }
  bool contains(int ix, int iy) const {
    return ix >= 0 && iy >= 0 && ix < geom_.nx && iy < geom_.ny;
  }
  /// World -> cell (floor). False (and *ix, *iy untouched) off the map or for
  /// non-finite input.
  bool world_to_map(double wx, double wy, int* ix, int* iy) const;
  /// World -> cell without the bounds check (floor, saturated to int range).
  void world_to_map_unbounded(double wx, double wy, int* ix, int* iy) const;
  /// Centre of cell (ix, iy) in world coordinates.
  void map_to_world(int ix, int iy, double* wx, double* wy) const;

  std::uint8_t at(int ix, int iy) const { return contains(ix, iy) ? cells_[index(ix, iy)] : outside_; }
  /// Value of the cell containing a world point; outside() off the map.
  std::uint8_t at_world(double wx, double wy) const;

  /// Writes one cell; records the change if the value differs. Cells off the
  /// map are ignored. Never allocates.
  void set(int ix, int iy, std::uint8_t v);
  /// Writes every cell of window w (clipped) to v, recording the window.
  void fill(const Window& w, std::uint8_t v);
  /// Copies src's cells into this map. Same geometry: in place, recording the
  /// bounding windows of differing cells row by row (no allocation). Other
  /// geometry: takes src's geometry and cells, everything dirty. The outside
  /// value is copied too.
  void copy_from(const Costmap2D& src);

  const std::uint8_t* data() const { return cells_.data(); }
  /// Raw write access: the caller records what it changed with mark_dirty()
  /// (or mark_all_dirty()).
  std::uint8_t* mutable_data() { return cells_.data(); }

  /// A lookup view of this map's host memory (device_costmap.hpp). A device
  /// copy takes the same view with `cells` pointing to device memory.
  DeviceCostmapView view() const;

  // ---- change tracking ----
  /// Monotonic counter bumped by every recorded change.
  std::uint64_t version() const { return version_; }
  /// Windows changed since clear_changes() (disjointness not guaranteed). If
  /// all_dirty() the whole map must be treated as changed and the list is empty.
  const std::vector<Window>& dirty_windows() const { return dirty_; }
  bool all_dirty() const { return all_dirty_; }
  /// Bounding box of everything changed (the full map when all_dirty()).
  Window dirty_bounds() const;
  /// Records a changed window (clipped). Never allocates.
  void mark_dirty(const Window& w);
  void mark_all_dirty();
  void clear_changes();

  std::size_t count(std::uint8_t v) const;

 private:
  CostmapGeometry geom_;
  std::vector<std::uint8_t> cells_;
  std::uint8_t outside_ = LETHAL_OBSTACLE;
  std::uint64_t version_ = 0;
  std::vector<Window> dirty_;  // capacity kMaxDirtyWindows, reserved at construction
  bool all_dirty_ = true;
  double inv_res_ = 20.0;
};

}  // namespace costmap2d
}  // namespace mppi
