// The simulated 2D LiDAR and its scan mapper (mppi/ground_world/lidar.hpp).
#include "mppi/ground_world/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "grid_index.hpp"
#include "mppi/philox.hpp"

namespace mppi {
namespace ground_world {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr std::uint32_t kLidarStream = 0x4C494452u;  // "LIDR"

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

float beam_normal(std::uint64_t seed, std::uint64_t scan, std::uint32_t beam) {
  const std::uint32_t ctr[4] = {beam, static_cast<std::uint32_t>(scan), static_cast<std::uint32_t>(scan >> 32),
                                kLidarStream};
  std::uint32_t key[2];
  philox::make_key(seed, key);
  std::uint32_t r[4];
  philox::philox4x32_10(ctr, key, r);
  float z0, z1;
  philox::box_muller(philox::uniform_from_bits(r[0]), philox::uniform_from_bits(r[1]), &z0, &z1);
  return z0;
}

}  // namespace

bool LidarParams::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (beams < 1) return fail("lidar beams: must be >= 1, got " + std::to_string(beams) + "; e.g. 360");
  if (beams > 1000000) return fail("lidar beams: at most 1000000, got " + std::to_string(beams));
  if (!std::isfinite(fov) || !(fov > 0.0) || fov > kTwoPi + 1e-9)
    return fail("lidar fov: must be in (0, 2 pi] [rad], got " + num(fov) +
                "; give radians, e.g. 6.2831853 for a full circle or 4.71 for 270 degrees");
  if (!std::isfinite(max_range) || !(max_range > 0.0))
    return fail("lidar max_range: must be > 0 [m], got " + num(max_range) + "; e.g. 10");
  if (!std::isfinite(min_range) || min_range < 0.0 || !(min_range < max_range))
    return fail("lidar min_range: must be >= 0 and < max_range (" + num(max_range) + ") [m], got " +
                num(min_range) + "; e.g. 0.05");
  if (!std::isfinite(noise_stddev) || noise_stddev < 0.0)
    return fail("lidar noise_stddev: must be >= 0 [m], got " + num(noise_stddev) + "; use 0 for exact ranges");
  if (!std::isfinite(mount.x) || !std::isfinite(mount.y) || !std::isfinite(mount.yaw))
    return fail("lidar mount: x, y and yaw must be finite [m, rad]; e.g. {x: 0.2, y: 0, yaw: 0}");
  return true;
}

bool Lidar2D::configure(const LidarParams& p, std::string* error) {
  if (!p.validate(error)) return false;
  params_ = p;
  const bool full = p.fov >= kTwoPi - 1e-9;
  if (p.beams == 1) {
    angle_min_ = 0.0;
    angle_increment_ = 0.0;
  } else if (full) {
    angle_min_ = -0.5 * kTwoPi;
    angle_increment_ = kTwoPi / p.beams;
  } else {
    angle_min_ = -0.5 * p.fov;
    angle_increment_ = p.fov / (p.beams - 1);
  }
  const std::size_t n = static_cast<std::size_t>(p.beams);
  cos_.resize(n);
  sin_.resize(n);
  for (std::size_t b = 0; b < n; ++b) {
    const double a = beam_angle(static_cast<int>(b));
    cos_[b] = std::cos(a);
    sin_[b] = std::sin(a);
  }
  ranges_.assign(n, std::numeric_limits<float>::infinity());
  hit_ids_.assign(n, World2D::kNone);
  next_scan_ = 0;
  return true;
}

Pose2 Lidar2D::sensor_pose(const Pose2& robot) const {
  const Vec2 p = transform(robot, {params_.mount.x, params_.mount.y});
  return {p.x, p.y, robot.yaw + params_.mount.yaw};
}

const float* Lidar2D::scan(const World2D& world, const Pose2& robot, std::uint64_t scan_index) {
  const Pose2 s = sensor_pose(robot);
  if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.yaw)) {
    std::fill(ranges_.begin(), ranges_.end(), std::numeric_limits<float>::quiet_NaN());
    std::fill(hit_ids_.begin(), hit_ids_.end(), World2D::kNone);
    return ranges_.data();
  }
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const Vec2 origin{s.x, s.y};
  const double lo = params_.min_range, hi = params_.max_range;
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t b = 0; b < ranges_.size(); ++b) {
    const Vec2 dir{c * cos_[b] - sn * sin_[b], sn * cos_[b] + c * sin_[b]};
    const World2D::Hit hit = world.ray_cast(origin, dir, hi);
    hit_ids_[b] = hit.obstacle;
    if (!(hit.distance <= hi)) {
      ranges_[b] = inf;
      hit_ids_[b] = World2D::kNone;
    } else if (hit.distance < lo) {
      ranges_[b] = -inf;
    } else {
      double r = hit.distance;
      if (params_.noise_stddev > 0.0)
        r += params_.noise_stddev * beam_normal(params_.seed, scan_index, static_cast<std::uint32_t>(b));
      ranges_[b] = static_cast<float>(std::min(hi, std::max(lo, r)));
    }
  }
  return ranges_.data();
}

// ---- mapper ----

namespace {

/// Calls visit(ix, iy) for the cells of a grid nx x ny from the one holding
/// (sx, sy) to the one holding (ex, ey), in grid units, along the segment
/// (Amanatides-Woo), clipped to the grid; `last` false skips the final cell
/// (when it lies in the grid).
template <class F>
void traverse(double sx, double sy, double ex, double ey, bool last, int nx, int ny, F&& visit) {
  // Liang-Barsky clip of the segment to [0, nx] x [0, ny].
  double u0 = 0.0, u1 = 1.0;
  const double ddx = ex - sx, ddy = ey - sy;
  const double p[4] = {-ddx, ddx, -ddy, ddy};
  const double q[4] = {sx, nx - sx, sy, ny - sy};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return;
      continue;
    }
    const double u = q[k] / p[k];
    if (p[k] < 0.0) u0 = std::max(u0, u);
    else u1 = std::min(u1, u);
  }
  if (!(u0 <= u1)) return;
  if (u1 < 1.0) last = true;  // the end lies outside: every cell inside is passed through
  const double cx0 = sx + u0 * ddx, cy0 = sy + u0 * ddy;
  ex = sx + u1 * ddx;
  ey = sy + u1 * ddy;
  sx = cx0;
  sy = cy0;
  int ix = floor_clamped(sx, -1, nx), iy = floor_clamped(sy, -1, ny);
  const int jx = floor_clamped(ex, -1, nx), jy = floor_clamped(ey, -1, ny);
  const double dx = ex - sx, dy = ey - sy;
  const int stx = dx > 0 ? 1 : -1, sty = dy > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double tdx = dx != 0 ? 1.0 / std::abs(dx) : inf, tdy = dy != 0 ? 1.0 / std::abs(dy) : inf;
  double tmx = dx > 0 ? (ix + 1 - sx) * tdx : dx < 0 ? (sx - ix) * tdx : inf;
  double tmy = dy > 0 ? (iy + 1 - sy) * tdy : dy < 0 ? (sy - iy) * tdy : inf;
  const long steps = std::labs(static_cast<long>(jx) - ix) + std::labs(static_cast<long>(jy) - iy);
  for (long k = 0; k <= steps; ++k) {
    if (k == steps && !last) break;
    visit(ix, iy);
    if (tmx < tmy) {
      tmx += tdx;
      ix += stx;
    } else {
      tmy += tdy;
      iy += sty;
    }
  }
}

}  // namespace

bool ScanMapper::check_grid(const VoxelGrid& grid, std::string* error) {
  if (grid.nz() != 1 || grid.nx() < 1 || grid.ny() < 1) {
    if (error)
      *error = "scan mapper: the observed grid must have one layer (nz == 1), got " + std::to_string(grid.nx()) +
               " x " + std::to_string(grid.ny()) + " x " + std::to_string(grid.nz()) +
               "; give the ground map a single z layer";
    return false;
  }
  return true;
}

bool ScanMapper::make_observed(const GridGeometry& geometry, VoxelGrid* grid, std::string* error) {
  if (!geometry.IsValid(error)) return false;
  if (geometry.size[2] != 1) {
    if (error) *error = "scan mapper: the observed grid must have one layer (nz == 1); set size z to 1";
    return false;
  }
  grid->reset(geometry, Cell::kUnknown);
  return true;
}

bool ScanMapper::integrate(const Lidar2D& lidar, const Pose2& robot, const float* ranges, VoxelGrid* grid,
                           Stats* stats, std::string* error) const {
  if (!check_grid(*grid, error)) return false;
  if (!lidar.configured()) {
    if (error) *error = "scan mapper: the lidar is not configured; call Lidar2D::configure() first";
    return false;
  }
  const GridGeometry& g = grid->geometry();
  const double ox = g.origin[0], oy = g.origin[1], rx = g.resolution[0], ry = g.resolution[1];
  const Pose2 s = lidar.sensor_pose(robot);
  if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.yaw)) {
    if (error) *error = "scan mapper: the robot pose is not finite; pass the pose the scan was taken from";
    return false;
  }
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const double sx = (s.x - ox) / rx, sy = (s.y - oy) / ry;
  const double max_range = lidar.params().max_range;
  // A return's point is taken a hair beyond the surface so that it falls in
  // the obstacle's cell when the surface lies on a cell border.
  const double nudge = 1e-6 * std::min(rx, ry);
  Stats st;
  auto write = [&](int ix, int iy, Cell v, std::size_t* counter) {
    if (!grid->contains_index(ix, iy, 0)) return;
    if (grid->at(ix, iy, 0) != v) {
      grid->set(ix, iy, 0, v);
      ++*counter;
    }
  };
  const int n = lidar.beams();
  for (int pass = 0; pass < 2; ++pass) {
    for (int b = 0; b < n; ++b) {
      const float r = ranges[b];
      if (std::isnan(r) || r == -std::numeric_limits<float>::infinity()) continue;
      const bool ret = std::isfinite(r);
      if (pass == 1 && !ret) continue;
      const double ca = lidar.beam_cos(b), sa = lidar.beam_sin(b);
      const double dx = c * ca - sn * sa, dy = sn * ca + c * sa;
      const double len = ret ? std::min(static_cast<double>(r), max_range) + nudge : max_range;
      const double ex = sx + dx * len / rx, ey = sy + dy * len / ry;
      if (pass == 0) {
        traverse(sx, sy, ex, ey, !ret, grid->nx(), grid->ny(),
                 [&](int ix, int iy) { write(ix, iy, Cell::kFree, &st.freed); });
      } else {
        write(floor_clamped(ex, -1, grid->nx()), floor_clamped(ey, -1, grid->ny()), Cell::kOccupied, &st.occupied);
      }
    }
  }
  if (stats) *stats = st;
  return true;
}

}  // namespace ground_world
}  // namespace mppi
