// fov_observer: the partially observable case (POC). The map starts all
// unknown; every update copies the world cells inside the field-of-view mask
// F_fov (f_x x f_y x f_z) oriented by f_theta.
//
// Mask (in the horizontal plane, relative to the centre of the vehicle's cell,
// rotated by f_theta): `forward` covers u in [-rx/2, f_x*rx - rx/2), i.e. the
// vehicle's cell and f_x - 1 cells ahead, and v in [-f_y*ry/2, f_y*ry/2);
// `centered` covers u in [-f_x*rx/2, f_x*rx/2). A cell belongs to the mask if
// its centre does. Vertically it spans the layers
// [l - f_z/2, l + (f_z - 1)/2] around the vehicle's layer l (the paper's
// [int(-f_z/2) + l, int(f_z/2) + l] for odd f_z).
#include <cmath>

#include "basic.hpp"
#include "mppi/mission.hpp"

namespace mppi {
namespace maps {

void FovObserverSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("fov", &fov_, std::vector<double>{5.0, 5.0, 3.0}).size(3).positive()
      .describe("field of view f_x (ahead), f_y (across), f_z (vertical), in `units` (the paper: 5 x 5 x 3 m)");
  p.add("units", &units_, std::string("m")).choices({"m", "cells"})
      .describe("units of fov: metres (rounded to whole cells) or cells and layers");
  p.add("anchor", &anchor_, std::string("forward")).choices({"forward", "centered"})
      .describe("forward: the mask starts at the vehicle's cell and extends ahead (the paper's figure); "
                "centered: the vehicle's cell is the mask's centre");
  p.add("orientation", &orientation_, std::string("goal_angle")).choices({"goal_angle", "bearing", "yaw"})
      .describe("f_theta: goal_angle = direction from the previous goal (or the start) to the current goal "
                "(the paper's angle between the current and next goal), bearing = from the vehicle to the "
                "current goal, yaw = the vehicle's heading");
  p.add("outside", &outside_, std::string("free")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

bool FovObserverSource::on_validate(std::string* error) const {
  if (fov_.size() != 3) {
    *error = "fov needs 3 values [f_x, f_y, f_z]";
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (!(fov_[i] > 0.0) || !std::isfinite(fov_[i])) {
      *error = fmt::format("fov[{}] = {} must be > 0", i, fov_[i]);
      return false;
    }
    if (units_ == "cells" && std::fabs(fov_[i] - std::round(fov_[i])) > 1e-9) {
      *error = fmt::format("fov[{}] = {} is not a whole number of cells; use units: m or round it", i, fov_[i]);
      return false;
    }
  }
  return true;
}

void FovObserverSource::on_init(const InitContext& ctx) {
  parse_outside(outside_);
  world_ = ctx.world;
  if (!world_)
    throw PluginError("fov_observer reads the world grid through its field of view but none was given; add a "
                      "`world` map source (e.g. forest or grid_file) to the pipeline");
  const GridGeometry& g = world_->geometry();
  for (int i = 0; i < 3; ++i) {
    const double n = units_ == "cells" ? std::round(fov_[i]) : std::round(fov_[i] / g.resolution[i]);
    mask_[i] = static_cast<int>(std::max(1.0, std::min(n, 1e9)));
  }
  if (mask_[0] > g.size[0] || mask_[1] > g.size[1] || mask_[2] > g.size[2])
    throw PluginError(fmt::format("field of view {:g} x {:g} x {:g} {} ({} x {} x {} cells) is larger than the map "
                                  "({} x {} x {} cells, {}); reduce `fov`",
                                  fov_[0], fov_[1], fov_[2], units_, mask_[0], mask_[1], mask_[2], g.size[0],
                                  g.size[1], g.size[2], extent_text(g)));
  forward_ = anchor_ == "forward";
  rule_ = orientation_ == "goal_angle" ? Rule::kGoalAngle : orientation_ == "bearing" ? Rule::kBearing : Rule::kYaw;
  if (ctx.mission) {
    start_ = ctx.mission->start_position;
    have_start_ = true;
  }
}

void FovObserverSource::initialize(VoxelGrid& grid) {
  grid.reset(world_->geometry(), Cell::kUnknown);
  grid.set_outside(parse_outside(outside_));
  have_leg_ = false;
  leg_goal_index_ = -1;
}

double FovObserverSource::orientation(const MapUpdateInput& in) {
  const Reference* ref = in.reference;
  auto angle = [](double dx, double dy, double* out) {
    if (std::hypot(dx, dy) < 1e-6) return false;
    *out = std::atan2(dy, dx);
    return true;
  };
  double a = in.yaw;
  if (ref && rule_ == Rule::kGoalAngle) {
    if (!have_leg_) {
      leg_from_ = have_start_ ? start_ : in.position;
      leg_to_ = ref->goal.position;
      leg_goal_index_ = ref->goal_index;
      have_leg_ = true;
    } else if (ref->goal_index != leg_goal_index_) {
      leg_from_ = leg_to_;  // the goal just reached starts the new leg
      leg_to_ = ref->goal.position;
      leg_goal_index_ = ref->goal_index;
    }
    leg_to_ = ref->goal.position;
    if (angle(leg_to_[0] - leg_from_[0], leg_to_[1] - leg_from_[1], &a)) return a;
  }
  if (ref && rule_ != Rule::kYaw) {
    if (angle(ref->goal.position[0] - in.position[0], ref->goal.position[1] - in.position[1], &a)) return a;
  }
  return in.yaw;
}

void FovObserverSource::update(const MapUpdateInput& in, VoxelGrid& grid) {
  if (grid.cell_count() != world_->cell_count()) return;  // not initialised by us
  const GridGeometry& g = world_->geometry();
  const double theta = orientation(in);
  last_angle_ = theta;
  const double c = std::cos(theta), s = std::sin(theta);
  const double rx = g.resolution[0], ry = g.resolution[1];
  const double lx = mask_[0] * rx, ly = mask_[1] * ry;
  const double u0 = forward_ ? -0.5 * rx : -0.5 * lx;
  const double u1 = u0 + lx, v0 = -0.5 * ly, v1 = 0.5 * ly;
  // The vehicle's cell (it may lie outside the grid: the mask is clipped).
  double cell[3], ctr[3];
  for (int i = 0; i < 3; ++i) {
    cell[i] = std::floor((in.position[i] - g.origin[i]) / g.resolution[i]);
    if (!std::isfinite(cell[i])) return;
    cell[i] = std::max(-1e9, std::min(1e9, cell[i]));
    ctr[i] = g.origin[i] + (cell[i] + 0.5) * g.resolution[i];
  }
  const double reach = std::hypot(std::max(std::fabs(u0), std::fabs(u1)), 0.5 * ly) + std::max(rx, ry);
  auto clip = [](double v, int n) { return static_cast<int>(std::max(0.0, std::min(static_cast<double>(n - 1), v))); };
  const int x_lo = clip(std::floor((ctr[0] - reach - g.origin[0]) / rx), g.size[0]);
  const int x_hi = clip(std::floor((ctr[0] + reach - g.origin[0]) / rx), g.size[0]);
  const int y_lo = clip(std::floor((ctr[1] - reach - g.origin[1]) / ry), g.size[1]);
  const int y_hi = clip(std::floor((ctr[1] + reach - g.origin[1]) / ry), g.size[1]);
  const double z_first = cell[2] - mask_[2] / 2, z_last = cell[2] + (mask_[2] - 1) / 2;
  if (z_last < 0 || z_first > g.size[2] - 1) return;
  const int z_lo = clip(z_first, g.size[2]), z_hi = clip(z_last, g.size[2]);
  const double eps = 1e-9;
  for (int iy = y_lo; iy <= y_hi; ++iy) {
    const double dy = g.origin[1] + (iy + 0.5) * ry - ctr[1];
    for (int ix = x_lo; ix <= x_hi; ++ix) {
      const double dx = g.origin[0] + (ix + 0.5) * rx - ctr[0];
      const double u = c * dx + s * dy, v = -s * dx + c * dy;
      if (u < u0 - eps || u >= u1 - eps || v < v0 - eps || v >= v1 - eps) continue;
      for (int iz = z_lo; iz <= z_hi; ++iz) grid.set(ix, iy, iz, world_->at(ix, iy, iz));
    }
  }
}

}  // namespace maps
}  // namespace mppi
