// costmap_inbox.cpp - see costmap_inbox.hpp.
#include "costmap_inbox.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace mppi {
namespace maps {
namespace {

bool finite(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return ((b >> 52) & 0x7ff) != 0x7ff;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

void CostmapInbox::reset(const GridGeometry& grid, const CostmapInboxOptions& options) {
  std::lock_guard<std::mutex> lk(mu_);
  geom_ = grid;
  options_ = options;
  staged_.assign(static_cast<std::size_t>(grid.size[0]) * grid.size[1], static_cast<std::int8_t>(Cell::kUnknown));
  version_ = 1;
  applied_version_ = 0;
  have_full_ = false;
}

bool CostmapInbox::refuse(std::atomic<std::uint64_t>* kind, std::string* why, const std::string& text) {
  refused_.fetch_add(1);
  if (kind) kind->fetch_add(1);
  if (why) *why = text;
  return false;
}

Cell CostmapInbox::cell_of(std::uint8_t v, bool occupancy) const {
  if (occupancy) {
    const int o = static_cast<std::int8_t>(v);
    if (o < 0) return options_.unknown;
    return o >= options_.lethal_occupancy ? Cell::kOccupied : Cell::kFree;
  }
  if (v == 255) return options_.unknown;
  return v >= options_.lethal_cost ? Cell::kOccupied : Cell::kFree;
}

void CostmapInbox::write(int x0, int y0, std::uint32_t sx, std::uint32_t sy, const std::uint8_t* data,
                         bool occupancy) {
  const int nx = geom_.size[0], ny = geom_.size[1];
  for (std::uint32_t j = 0; j < sy; ++j) {
    const long gy = static_cast<long>(y0) + j;
    if (gy < 0 || gy >= ny) continue;
    for (std::uint32_t i = 0; i < sx; ++i) {
      const long gx = static_cast<long>(x0) + i;
      if (gx < 0 || gx >= nx) continue;
      staged_[static_cast<std::size_t>(gy) * nx + static_cast<std::size_t>(gx)] =
          static_cast<std::int8_t>(cell_of(data[static_cast<std::size_t>(j) * sx + i], occupancy));
    }
  }
  ++version_;
}

bool CostmapInbox::accept(const ReceivedCostmap& m, std::string* why) {
  received_.fetch_add(1);
  const char* kind = m.occupancy ? "occupancy grid" : "costmap";
  if (m.size_x == 0 || m.size_y == 0 ||
      static_cast<std::uint64_t>(m.size_x) * m.size_y != static_cast<std::uint64_t>(m.data_size))
    return refuse(&refused_size_, why,
                  std::string(kind) + " refused: size " + std::to_string(m.size_x) + " x " + std::to_string(m.size_y) +
                      " does not match its " + std::to_string(m.data_size) + " data bytes");
  if (m.frame_id != options_.frame)
    return refuse(&refused_frame_, why,
                  std::string(kind) + " refused: frame '" + m.frame_id.substr(0, 64) + "', expected '" +
                      options_.frame + "' (set the map source's frame)");
  const double res = geom_.resolution[0];
  if (!finite(m.resolution) || !finite(m.origin_x) || !finite(m.origin_y) || std::fabs(m.resolution - res) > 1e-4 * res)
    return refuse(&refused_geometry_, why,
                  std::string(kind) + " refused: resolution " + num(m.resolution) + " m, the grid's is " + num(res) +
                      " m (set the map source's resolution to the costmap's)");
  const auto& q = m.origin_rotation;
  if (!finite(q[0]) || !finite(q[1]) || !finite(q[2]) || !finite(q[3]) || std::fabs(q[0]) > 1e-6 ||
      std::fabs(q[1]) > 1e-6 || std::fabs(q[2]) > 1e-6)
    return refuse(&refused_geometry_, why, std::string(kind) + " refused: its origin is rotated (costmaps are axis-aligned)");
  const double fx = (m.origin_x - geom_.origin[0]) / res, fy = (m.origin_y - geom_.origin[1]) / res;
  if (std::fabs(fx) > 1e9 || std::fabs(fy) > 1e9 || std::fabs(fx - std::round(fx)) > 1e-3 ||
      std::fabs(fy - std::round(fy)) > 1e-3)
    return refuse(&refused_geometry_, why,
                  std::string(kind) + " refused: origin (" + num(m.origin_x) + ", " + num(m.origin_y) +
                      ") is not on the grid's cell lattice (grid origin (" + num(geom_.origin[0]) + ", " +
                      num(geom_.origin[1]) + "), resolution " + num(res) + ")");
  std::lock_guard<std::mutex> lk(mu_);
  full_x0_ = static_cast<int>(std::lround(fx));
  full_y0_ = static_cast<int>(std::lround(fy));
  full_sx_ = m.size_x;
  full_sy_ = m.size_y;
  full_occupancy_ = m.occupancy;
  have_full_ = true;
  write(full_x0_, full_y0_, m.size_x, m.size_y, m.data, m.occupancy);
  accepted_.fetch_add(1);
  return true;
}

bool CostmapInbox::accept(const ReceivedUpdate& u, std::string* why) {
  received_.fetch_add(1);
  if (u.size_x == 0 || u.size_y == 0 ||
      static_cast<std::uint64_t>(u.size_x) * u.size_y != static_cast<std::uint64_t>(u.data_size))
    return refuse(&refused_size_, why,
                  "costmap update refused: size " + std::to_string(u.size_x) + " x " + std::to_string(u.size_y) +
                      " does not match its " + std::to_string(u.data_size) + " data bytes");
  if (u.frame_id != options_.frame)
    return refuse(&refused_frame_, why,
                  "costmap update refused: frame '" + u.frame_id.substr(0, 64) + "', expected '" + options_.frame + "'");
  std::lock_guard<std::mutex> lk(mu_);
  if (!have_full_) return refuse(&refused_geometry_, why, "costmap update refused: no full costmap received yet");
  if (static_cast<std::uint64_t>(u.x) + u.size_x > full_sx_ || static_cast<std::uint64_t>(u.y) + u.size_y > full_sy_)
    return refuse(&refused_geometry_, why,
                  "costmap update refused: window (" + std::to_string(u.x) + ", " + std::to_string(u.y) + ") + (" +
                      std::to_string(u.size_x) + " x " + std::to_string(u.size_y) + ") is outside the " +
                      std::to_string(full_sx_) + " x " + std::to_string(full_sy_) + " costmap");
  write(full_x0_ + static_cast<int>(u.x), full_y0_ + static_cast<int>(u.y), u.size_x, u.size_y, u.data,
        full_occupancy_);
  accepted_.fetch_add(1);
  return true;
}

std::size_t CostmapInbox::apply(VoxelGrid& grid) {
  std::unique_lock<std::mutex> lk(mu_, std::try_to_lock);
  if (!lk.owns_lock() || version_ == applied_version_) return 0;
  std::size_t changed = 0;
  const int nx = geom_.size[0], ny = geom_.size[1];
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      const Cell c = static_cast<Cell>(staged_[static_cast<std::size_t>(iy) * nx + ix]);
      if (grid.at(ix, iy, 0) != c) {
        grid.set(ix, iy, 0, c);
        ++changed;
      }
    }
  applied_version_ = version_;
  return changed;
}

}  // namespace maps
}  // namespace mppi
