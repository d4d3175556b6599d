// costmap2d.cpp - Costmap2D geometry, access and change tracking.
#include "mppi/costmap2d/costmap2d.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace mppi {
namespace costmap2d {

Window Window::clipped(int nx, int ny) const {
  Window w{std::max(x0, 0), std::max(y0, 0), std::min(x1, nx), std::min(y1, ny)};
  if (w.empty()) return Window{};
  return w;
}

Window Window::united(const Window& o) const {
  if (empty()) return o;
  if (o.empty()) return *this;
  return {std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
}

bool CostmapGeometry::IsValid(std::string* error) const {
  std::ostringstream os;
  if (nx <= 0 || ny <= 0) {
    os << "costmap size " << nx << " x " << ny << " cells: both must be > 0";
  } else if (static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) > kMaxCells) {
    os << "costmap size " << nx << " x " << ny << " cells exceeds " << kMaxCells
       << " cells: use a coarser resolution or a smaller map";
  } else if (!(resolution >= kMinResolution && resolution <= kMaxCoordinate)) {
    os << "costmap resolution " << resolution << " m: must be in [" << kMinResolution << ", "
       << kMaxCoordinate << "] m";
  } else if (!(std::fabs(origin_x) <= kMaxCoordinate && std::fabs(origin_y) <= kMaxCoordinate)) {
    os << "costmap origin (" << origin_x << ", " << origin_y << ") m: must be finite with |x|, |y| <= "
       << kMaxCoordinate << " m";
  } else {
    return true;
  }
  if (error) *error = os.str();
  return false;
}

Costmap2D::Costmap2D(const CostmapGeometry& g, std::uint8_t fill) { reset(g, fill); }

void Costmap2D::reset(const CostmapGeometry& g, std::uint8_t fill) {
  std::string err;
  if (!g.IsValid(&err)) throw std::invalid_argument(err);
  geom_ = g;
  inv_res_ = 1.0 / g.resolution;
  cells_.assign(static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny), fill);
  dirty_.reserve(kMaxDirtyWindows);
  mark_all_dirty();
}

bool Costmap2D::world_to_map(double wx, double wy, int* ix, int* iy) const {
  const double fx = (wx - geom_.origin_x) * inv_res_, fy = (wy - geom_.origin_y) * inv_res_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < geom_.nx && fy < geom_.ny)) return false;
  *ix = std::min(static_cast<int>(fx), geom_.nx - 1);
  *iy = std::min(static_cast<int>(fy), geom_.ny - 1);
  return true;
}

void Costmap2D::world_to_map_unbounded(double wx, double wy, int* ix, int* iy) const {
  constexpr double lo = std::numeric_limits<int>::min() / 2, hi = std::numeric_limits<int>::max() / 2;
  double fx = std::floor((wx - geom_.origin_x) * inv_res_), fy = std::floor((wy - geom_.origin_y) * inv_res_);
  if (!(fx >= lo)) fx = lo;  // NaN goes low too
  if (!(fy >= lo)) fy = lo;
  *ix = static_cast<int>(std::min(fx, hi));
  *iy = static_cast<int>(std::min(fy, hi));
}

void Costmap2D::map_to_world(int ix, int iy, double* wx, double* wy) const {
  *wx = geom_.origin_x + (ix + 0.5) * geom_.resolution;
  *wy = geom_.origin_y + (iy + 0.5) * geom_.resolution;
}

std::uint8_t Costmap2D::at_world(double wx, double wy) const {
  int ix, iy;
  return world_to_map(wx, wy, &ix, &iy) ? cells_[index(ix, iy)] : outside_;
}

void Costmap2D::set(int ix, int iy, std::uint8_t v) {
  if (!contains(ix, iy)) return;
  std::uint8_t& c = cells_[index(ix, iy)];
  if (c == v) return;
  c = v;
  mark_dirty({ix, iy, ix + 1, iy + 1});
}

void Costmap2D::fill(const Window& w, std::uint8_t v) {
  const Window c = w.clipped(geom_.nx, geom_.ny);
  if (c.empty()) return;
  for (int y = c.y0; y < c.y1; ++y) std::memset(&cells_[index(c.x0, y)], v, static_cast<std::size_t>(c.x1 - c.x0));
  mark_dirty(c);
}

void Costmap2D::copy_from(const Costmap2D& src) {
  outside_ = src.outside_;
  if (src.geom_ != geom_ || cells_.size() != src.cells_.size()) {
    geom_ = src.geom_;
    inv_res_ = src.inv_res_;
    cells_ = src.cells_;
    dirty_.reserve(kMaxDirtyWindows);
    mark_all_dirty();
    return;
  }
  // Differing cells of each row give one window per row; consecutive rows
  // whose spans overlap merge in mark_dirty().
  for (int y = 0; y < geom_.ny; ++y) {
    const std::uint8_t* s = &src.cells_[index(0, y)];
    std::uint8_t* d = &cells_[index(0, y)];
    if (std::memcmp(s, d, static_cast<std::size_t>(geom_.nx)) == 0) continue;
    int first = 0, last = geom_.nx - 1;
    while (s[first] == d[first]) ++first;
    while (s[last] == d[last]) --last;
    std::memcpy(d + first, s + first, static_cast<std::size_t>(last - first + 1));
    mark_dirty({first, y, last + 1, y + 1});
  }
}

DeviceCostmapView Costmap2D::view() const {
  DeviceCostmapView v;
  v.cells = cells_.data();
  v.nx = geom_.nx;
  v.ny = geom_.ny;
  v.origin_x = static_cast<float>(geom_.origin_x);
  v.origin_y = static_cast<float>(geom_.origin_y);
  v.inv_resolution = static_cast<float>(inv_res_);
  v.outside = outside_;
  return v;
}

Window Costmap2D::dirty_bounds() const {
  if (all_dirty_) return full_window();
  Window b;
  for (const Window& w : dirty_) b = b.united(w);
  return b;
}

void Costmap2D::mark_dirty(const Window& win) {
  const Window w = win.clipped(geom_.nx, geom_.ny);
  if (w.empty()) return;
  ++version_;
  if (all_dirty_) return;
  if (!dirty_.empty()) {
    // Merge with the last window when the union wastes little (a run of
    // neighbouring cells, consecutive rows of one object).
    Window& last = dirty_.back();
    const Window u = last.united(w);
    if (u.area() <= last.area() + w.area() + static_cast<std::size_t>(u.x1 - u.x0 + u.y1 - u.y0)) {
      last = u;
      return;
    }
  }
  if (dirty_.size() == kMaxDirtyWindows) {
    Window b = w;
    for (const Window& d : dirty_) b = b.united(d);
    dirty_.clear();
    dirty_.push_back(b);
    return;
  }
  dirty_.push_back(w);
}

void Costmap2D::mark_all_dirty() {
  all_dirty_ = true;
  dirty_.clear();
  ++version_;
}

void Costmap2D::clear_changes() {
  all_dirty_ = false;
  dirty_.clear();
}

std::size_t Costmap2D::count(std::uint8_t v) const {
  return static_cast<std::size_t>(std::count(cells_.begin(), cells_.end(), v));
}

}  // namespace costmap2d
}  // namespace mppi
