// VoxelPlanner (voxel_planner.hpp).
#include "voxel_planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace mppi::guidance {

bool parse_unknown_space(const std::string& w, UnknownSpace* out) {
  if (w == "free") *out = UnknownSpace::kFree;
  else if (w == "costly") *out = UnknownSpace::kCostly;
  else if (w == "forbidden") *out = UnknownSpace::kForbidden;
  else return false;
  return true;
}

const char* unknown_space_name(UnknownSpace u) {
  switch (u) {
    case UnknownSpace::kFree: return "free";
    case UnknownSpace::kCostly: return "costly";
    case UnknownSpace::kForbidden: return "forbidden";
  }
  return "?";
}

bool VoxelPlannerParams::validate(std::string* error) const {
  std::ostringstream os;
  if (!(std::isfinite(unknown_cost) && unknown_cost >= 0.0)) os << "unknown_cost " << unknown_cost << ": must be >= 0";
  else if (!(std::isfinite(cost_penalty) && cost_penalty >= 0.0))
    os << "cost_penalty " << cost_penalty << ": must be >= 0";
  else if (!(std::isfinite(clearance) && clearance >= 0.0)) os << "clearance " << clearance << " m: must be >= 0";
  else if (!(std::isfinite(inflation_radius) && inflation_radius >= clearance))
    os << "inflation_radius " << inflation_radius << " m: must be >= clearance (" << clearance << " m)";
  else if (!(z_min < z_max)) os << "altitude band [" << z_min << ", " << z_max << "] m is empty; set z_min < z_max";
  else if (max_expansions == 0) os << "max_expansions must be > 0";
  else if (!(std::isfinite(snap_radius) && snap_radius >= 0.0)) os << "snap_radius " << snap_radius << " m: must be >= 0";
  else return true;
  if (error) *error = os.str();
  return false;
}

void VoxelPlanner::cell_of(int n, int* x, int* y, int* z) const {
  *x = n % nx_;
  *y = (n / nx_) % ny_;
  *z = n / (nx_ * ny_);
}

std::array<double, 3> VoxelPlanner::centre(int n) const {
  int x, y, z;
  cell_of(n, &x, &y, &z);
  return grid_.center(x, y, z);
}

void VoxelPlanner::prepare_begin(const VoxelGrid& map) {
  const GridGeometry& g = map.geometry();
  if (!(grid_.geometry() == g) || grid_.cell_count() != map.cell_count()) {
    grid_.reset(g, Cell::kUnknown);
    nx_ = g.size[0];
    ny_ = g.size[1];
    nz_ = g.size[2];
    res_ = g.resolution;
    dist_.assign(grid_.cell_count(), 0.f);
    field_.assign(grid_.cell_count(), 0.f);
    cells_.reserve(std::max<std::size_t>(4096, 4 * static_cast<std::size_t>(nx_ + ny_ + nz_)));
    int k = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          dxyz_[k][0] = dx;
          dxyz_[k][1] = dy;
          dxyz_[k][2] = dz;
          dn_[k] = (dz * ny_ + dy) * nx_ + dx;
          len_[k] = std::sqrt(dx * dx * res_[0] * res_[0] + dy * dy * res_[1] * res_[1] + dz * dz * res_[2] * res_[2]);
          ++k;
        }
    kernel_radius_ = -1.0;
  }
  if (kernel_radius_ != p_.inflation_radius || !(kernel_geom_ == g)) {
    kernel_.clear();
    const double r = p_.inflation_radius;
    const int R[3] = {static_cast<int>(std::floor(r / res_[0])), static_cast<int>(std::floor(r / res_[1])),
                      static_cast<int>(std::floor(r / res_[2]))};
    for (int dz = -R[2]; dz <= R[2]; ++dz)
      for (int dy = -R[1]; dy <= R[1]; ++dy)
        for (int dx = -R[0]; dx <= R[0]; ++dx) {
          const double d = std::sqrt(dx * dx * res_[0] * res_[0] + dy * dy * res_[1] * res_[1] + dz * dz * res_[2] * res_[2]);
          if (d <= r) kernel_.push_back({dx, dy, dz, static_cast<float>(d)});
        }
    kernel_radius_ = r;
    kernel_geom_ = g;
  }
  std::memcpy(grid_.mutable_data(), map.data(), map.cell_count());
  std::fill(dist_.begin(), dist_.end(), static_cast<float>(p_.inflation_radius) + 1.f);
  cursor_ = 0;
  phase_ = Phase::kDistances;
}

void VoxelPlanner::prepare(const VoxelGrid& map) {
  prepare_begin(map);
  while (!prepare_step(0)) {
  }
}

bool VoxelPlanner::prepare_step(std::size_t work) {
  const std::int8_t* c = grid_.data();
  const std::size_t n = grid_.cell_count();
  const std::size_t limit = work > 0 ? work : std::numeric_limits<std::size_t>::max();
  std::size_t done = 0;
  const auto occ = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < nx_ && y < ny_ && z < nz_ &&
           c[grid_.index(x, y, z)] == static_cast<std::int8_t>(Cell::kOccupied);
  };
  // Distances from the occupied cells on an obstacle's surface (an interior
  // cell is never the nearest occupied cell of an open one).
  while (phase_ == Phase::kDistances && done < limit) {
    if (cursor_ >= n) {
      phase_ = Phase::kField;
      cursor_ = 0;
      break;
    }
    const std::size_t i = cursor_++;
    ++done;
    if (c[i] != static_cast<std::int8_t>(Cell::kOccupied)) continue;
    int x, y, z;
    cell_of(static_cast<int>(i), &x, &y, &z);
    if (occ(x - 1, y, z) && occ(x + 1, y, z) && occ(x, y - 1, z) && occ(x, y + 1, z) && occ(x, y, z - 1) &&
        occ(x, y, z + 1))
      continue;
    for (const Offset& o : kernel_) {
      const int xn = x + o.dx, yn = y + o.dy, zn = z + o.dz;
      if (xn < 0 || yn < 0 || zn < 0 || xn >= nx_ || yn >= ny_ || zn >= nz_) continue;
      float& d = dist_[grid_.index(xn, yn, zn)];
      d = std::min(d, o.d);
    }
    done += kernel_.size();
  }
  const bool band = nz_ > 1;
  const double span = p_.inflation_radius - p_.clearance;
  while (phase_ == Phase::kField && done < limit) {
    if (cursor_ >= n) {
      phase_ = Phase::kReady;
      break;
    }
    const std::size_t i = cursor_++;
    ++done;
    const double cz = grid_.geometry().origin[2] + (static_cast<double>(i / (static_cast<std::size_t>(nx_) * ny_)) + 0.5) *
                                                       grid_.geometry().resolution[2];
    const bool out_of_band = band && (cz < p_.z_min || cz > p_.z_max);
    const Cell v = static_cast<Cell>(c[i]);
    const double d = dist_[i];
    float f;
    if (v == Cell::kOccupied || out_of_band || d < p_.clearance ||
        (v == Cell::kUnknown && p_.unknown == UnknownSpace::kForbidden)) {
      f = -1.f;
    } else {
      double prox = 0.0;
      if (d < p_.inflation_radius) {
        const double q = span > 0.0 ? (p_.inflation_radius - d) / span : 1.0;
        prox = q * q;
      }
      if (v == Cell::kUnknown && p_.unknown == UnknownSpace::kCostly) prox += p_.unknown_cost;
      f = static_cast<float>(prox);
    }
    field_[i] = f;
  }
  return phase_ == Phase::kReady;
}

float VoxelPlanner::field_at(const std::array<double, 3>& p) const {
  int x, y, z;
  if (!grid_.world_to_index(p[0], p[1], p[2], &x, &y, &z)) return -1.f;
  return field_[grid_.index(x, y, z)];
}

bool VoxelPlanner::snap(int* ix, int* iy, int* iz) const {
  if (field_[grid_.index(*ix, *iy, *iz)] >= 0.f) return true;
  const int R[3] = {static_cast<int>(std::floor(p_.snap_radius / res_[0])),
                    static_cast<int>(std::floor(p_.snap_radius / res_[1])),
                    static_cast<int>(std::floor(p_.snap_radius / res_[2]))};
  double best = std::numeric_limits<double>::infinity();
  int bx = 0, by = 0, bz = 0;
  for (int dz = -R[2]; dz <= R[2]; ++dz)
    for (int dy = -R[1]; dy <= R[1]; ++dy)
      for (int dx = -R[0]; dx <= R[0]; ++dx) {
        const int x = *ix + dx, y = *iy + dy, z = *iz + dz;
        if (!grid_.contains_index(x, y, z) || field_[grid_.index(x, y, z)] < 0.f) continue;
        const double d = dx * dx * res_[0] * res_[0] + dy * dy * res_[1] * res_[1] + dz * dz * res_[2] * res_[2];
        if (d <= p_.snap_radius * p_.snap_radius && d < best) {
          best = d;
          bx = x;
          by = y;
          bz = z;
        }
      }
  if (!std::isfinite(best)) return false;
  *ix = bx;
  *iy = by;
  *iz = bz;
  return true;
}

bool VoxelPlanner::begin(const std::array<double, 3>& start, const std::array<double, 3>& goal, std::string* why,
                         bool* goal_unreachable) {
  if (goal_unreachable) *goal_unreachable = false;
  auto pt = [](const std::array<double, 3>& p) {
    std::ostringstream os;
    os << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
    return os.str();
  };
  auto fail = [&](const std::string& m, bool unreachable) {
    if (why) *why = m;
    if (goal_unreachable) *goal_unreachable = unreachable;
    return false;
  };
  if (grid_.cell_count() == 0 || phase_ != Phase::kReady) return fail("the planner has no prepared map", false);
  const GridGeometry& g = grid_.geometry();
  auto bounds = [&]() {
    std::ostringstream os;
    os << "[" << g.origin[0] << ", " << g.origin[0] + g.size[0] * g.resolution[0] << "] x [" << g.origin[1] << ", "
       << g.origin[1] + g.size[1] * g.resolution[1] << "] x [" << g.origin[2] << ", "
       << g.origin[2] + g.size[2] * g.resolution[2] << "] m";
    return os.str();
  };
  int gx, gy, gz, sx, sy, sz;
  if (!grid_.world_to_index(goal[0], goal[1], goal[2], &gx, &gy, &gz))
    return fail("goal " + pt(goal) + " is outside the map " + bounds(), true);
  if (!grid_.world_to_index(start[0], start[1], start[2], &sx, &sy, &sz))
    return fail("start " + pt(start) + " is outside the map " + bounds(), false);
  if (grid_.at(gx, gy, gz) == Cell::kOccupied)
    return fail("goal " + pt(goal) + " is inside an obstacle (its cell is occupied)", true);
  if (!snap(&gx, &gy, &gz)) {
    std::ostringstream os;
    os << "goal " << pt(goal) << " has no open cell within snap_radius " << p_.snap_radius
       << " m (clearance " << p_.clearance << " m from obstacles, altitude band [" << p_.z_min << ", " << p_.z_max
       << "] m" << (p_.unknown == UnknownSpace::kForbidden ? ", unknown space forbidden" : "") << ")";
    return fail(os.str(), true);
  }
  const int sx0 = sx, sy0 = sy, sz0 = sz;
  if (!snap(&sx, &sy, &sz))
    return fail("start " + pt(start) + " has no open cell within snap_radius (it is too close to obstacles)", false);
  start_in_ = start;
  goal_in_ = goal;
  const int gi = static_cast<int>(grid_.index(gx, gy, gz));
  const int si = static_cast<int>(grid_.index(sx, sy, sz));
  goal_ = centre(gi);
  int ogx, ogy, ogz;
  grid_.world_to_index(goal[0], goal[1], goal[2], &ogx, &ogy, &ogz);
  if (ogx == gx && ogy == gy && ogz == gz) goal_ = goal;
  start_ = (sx == sx0 && sy == sy0 && sz == sz0) ? start : centre(si);
  goal_node_ = gi;
  search_.begin(grid_.cell_count(), si, gi, heuristic(si), p_.max_expansions, p_.mode);
  return true;
}

gridsearch::Status VoxelPlanner::step(std::size_t slice) { return search_.run(*this, slice); }

void VoxelPlanner::path(std::vector<std::array<double, 3>>* out) {
  out->clear();
  if (search_.status() != gridsearch::Status::kFound) return;
  search_.path(&cells_);
  if (p_.mode == gridsearch::Mode::kAStar && p_.smooth) {
    // Shortcuts: from each kept cell, the farthest later cell in line of sight
    // whose straight move costs no more than the path between them.
    std::size_t w = 1;
    for (std::size_t i = 0; i + 1 < cells_.size();) {
      std::size_t j = i + 1;
      const double gi = search_.cost_to(cells_[i]);
      for (std::size_t k = i + 2; k < cells_.size(); ++k) {
        const double lc = line_cost(cells_[i], cells_[k]);
        if (lc < 0.0 || lc > search_.cost_to(cells_[k]) - gi + 1e-9) break;
        j = k;
      }
      cells_[w++] = cells_[j];
      i = j;
    }
    cells_.resize(w);
  }
  out->push_back(start_in_);
  if (start_ != start_in_) out->push_back(start_);
  for (std::size_t i = 1; i + 1 < cells_.size(); ++i) out->push_back(centre(cells_[i]));
  out->push_back(goal_);
  if (nz_ == 1 && out->size() > 2) {
    // One layer: the altitude goes linearly from the start's to the goal's along the path.
    double total = 0.0;
    for (std::size_t i = 1; i < out->size(); ++i)
      total += std::hypot((*out)[i][0] - (*out)[i - 1][0], (*out)[i][1] - (*out)[i - 1][1]);
    double s = 0.0;
    const double z0 = start_in_[2], z1 = goal_[2];
    for (std::size_t i = 1; i + 1 < out->size(); ++i) {
      s += std::hypot((*out)[i][0] - (*out)[i - 1][0], (*out)[i][1] - (*out)[i - 1][1]);
      (*out)[i][2] = total > 0.0 ? z0 + (z1 - z0) * s / total : z1;
    }
  }
}

int VoxelPlanner::successor(int s, int k) const {
  int x, y, z;
  cell_of(s, &x, &y, &z);
  const int xn = x + dxyz_[k][0], yn = y + dxyz_[k][1], zn = z + dxyz_[k][2];
  if (xn < 0 || yn < 0 || zn < 0 || xn >= nx_ || yn >= ny_ || zn >= nz_) return -1;
  return s + dn_[k];
}

double VoxelPlanner::move_cost(int s, int k, int n) const {
  const float cn = field_[static_cast<std::size_t>(n)];
  if (cn < 0.f) return -1.0;
  const int* d = dxyz_[k];
  const int axes = (d[0] != 0) + (d[1] != 0) + (d[2] != 0);
  if (axes > 1) {
    // The cells the move passes beside: s plus every proper subset of its steps.
    const int sx = d[0] * 1, sy = d[1] * nx_, sz = d[2] * nx_ * ny_;
    const int parts[3] = {sx, sy, sz};
    for (int m = 1; m < 7; ++m) {
      int off = 0, used = 0;
      for (int a = 0; a < 3; ++a)
        if ((m >> a) & 1) {
          if (d[a] == 0) { used = -1; break; }
          off += parts[a];
          ++used;
        }
      if (used <= 0 || used == axes) continue;
      if (field_[static_cast<std::size_t>(s + off)] < 0.f) return -1.0;
    }
  }
  const double mean = 0.5 * (double(field_[static_cast<std::size_t>(s)]) + double(cn));
  return len_[k] * (1.0 + p_.cost_penalty * mean);
}

double VoxelPlanner::straight_length(int a, int b) const {
  int ax, ay, az, bx, by, bz;
  cell_of(a, &ax, &ay, &az);
  cell_of(b, &bx, &by, &bz);
  const double dx = (bx - ax) * res_[0], dy = (by - ay) * res_[1], dz = (bz - az) * res_[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double VoxelPlanner::heuristic(int n) const { return straight_length(n, goal_node_); }

double VoxelPlanner::line_cost(int a, int b) const {
  int p[3], t[3];
  cell_of(a, &p[0], &p[1], &p[2]);
  cell_of(b, &t[0], &t[1], &t[2]);
  int step[3];
  double tmax[3], tdelta[3];
  int left = 0;
  for (int i = 0; i < 3; ++i) {
    const int d = t[i] - p[i];
    step[i] = d > 0 ? 1 : -1;
    left += std::abs(d);
    if (d == 0) {
      tmax[i] = tdelta[i] = std::numeric_limits<double>::infinity();
    } else {
      tdelta[i] = 1.0 / std::abs(d);
      tmax[i] = 0.5 * tdelta[i];  // from the cell centre to its border
    }
  }
  float v = field_[static_cast<std::size_t>(a)];
  if (v < 0.f) return -1.0;
  double sum = v;
  int count = 1;
  while (left-- > 0) {
    const int i = tmax[0] <= tmax[1] ? (tmax[0] <= tmax[2] ? 0 : 2) : (tmax[1] <= tmax[2] ? 1 : 2);
    p[i] += step[i];
    tmax[i] += tdelta[i];
    v = field_[grid_.index(p[0], p[1], p[2])];
    if (v < 0.f) return -1.0;
    sum += v;
    ++count;
  }
  return straight_length(a, b) * (1.0 + p_.cost_penalty * sum / count);
}

bool VoxelPlanner::segment_blocked(const std::array<double, 3>& a, const std::array<double, 3>& b) const {
  // Samples at a quarter of the finest cell edge.
  const double len = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                               (b[2] - a[2]) * (b[2] - a[2]));
  const double h = 0.25 * std::min({res_[0], res_[1], res_[2]});
  const int n = std::max(1, static_cast<int>(std::ceil(len / h)));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const std::array<double, 3> q{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
    if (field_at(q) < 0.f) return true;
  }
  return false;
}

}  // namespace mppi::guidance
