#include "forest.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "mppi/mission.hpp"

namespace mppi {
namespace maps {

namespace {

/// A landing leg after the last goal, as the reference provider declares it
/// (extension values land_at_end and landing_height): its column is kept clear.
bool landing_column(const InitContext& ctx, double* height) {
  const int land = ctx.reference_extension("land_at_end"), h = ctx.reference_extension("landing_height");
  if (!ctx.reference || land < 0 || ctx.reference->extension[static_cast<std::size_t>(land)] == 0.f) return false;
  *height = h >= 0 ? ctx.reference->extension[static_cast<std::size_t>(h)] : 0.0;
  return true;
}
constexpr double kEps = 1e-9;

// Lattice positions p0 + k * spacing inside [lo, hi] (inclusive, with a tolerance).
std::vector<double> lattice(double p0, double spacing, double lo, double hi) {
  std::vector<double> out;
  const double k0 = std::ceil((lo - p0) / spacing - kEps);
  for (double k = k0;; k += 1.0) {
    const double p = p0 + k * spacing;
    if (p > hi + kEps) break;
    out.push_back(p);
    if (out.size() > 100000) break;
  }
  return out;
}

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Distance from p to the segment a-b.
double segment_distance(const std::array<double, 3>& p, const std::array<double, 3>& a,
                        const std::array<double, 3>& b) {
  double ab[3], ap[3], l2 = 0, t = 0;
  for (int i = 0; i < 3; ++i) {
    ab[i] = b[i] - a[i];
    ap[i] = p[i] - a[i];
    l2 += ab[i] * ab[i];
    t += ab[i] * ap[i];
  }
  t = l2 > 0 ? std::clamp(t / l2, 0.0, 1.0) : 0.0;
  double d2 = 0;
  for (int i = 0; i < 3; ++i) d2 += (ap[i] - t * ab[i]) * (ap[i] - t * ab[i]);
  return std::sqrt(d2);
}
}  // namespace

void ForestSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("mode", &mode_, std::string("2d")).choices({"2d", "3d"})
      .describe("2d: vertical cylinders only (the paper's 2D scenario); 3d: adds layers of horizontal cylinders");
  p.add("layout", &layout_, std::string("grid")).choices({"grid", "random"})
      .describe("grid: cylinders on a square lattice (the paper); random: uniformly placed cylinders (other forests)");
  p.add("size", &size_, std::vector<double>{40.0, 40.0, 8.5}).size(3).positive().unit("m")
      .describe("forest extent along x, y, z from the world origin; cylinders stand in [0, size]");
  p.add("spacing", &spacing_, 4.0).positive().unit("m")
      .describe("distance between neighbouring cylinders of the lattice (vertical and horizontal)");
  p.add("radius", &radius_, 0.16).positive().unit("m").describe("cylinder radius");
  p.add("offset", &offset_, std::vector<double>{2.0, 2.0}).size(2).unit("m")
      .describe("x, y of one vertical cylinder of the lattice (grid phase); the default keeps the paper's goals "
                "and a start at the origin between cylinders");
  p.add("horizontal_axis", &horizontal_axis_, std::string("x")).choices({"x", "y"})
      .describe("3d mode: axis the horizontal cylinders run along");
  p.add("horizontal_heights", &horizontal_heights_, std::vector<double>{3.0, 6.0}).size_range(0, 64).unit("m")
      .describe("3d mode: heights of the layers of horizontal cylinders (the paper: 3 and 6 m)");
  p.add("horizontal_offset", &horizontal_offset_, 0.0).unit("m")
      .describe("3d mode: lateral position of one horizontal cylinder (y for axis x, x for axis y); the "
                "default puts them between the rows of vertical cylinders, clear of the landing at G4");
  p.add("margin", &margin_, 1.0).at_least(0.0).unit("m")
      .describe("free space the map extends beyond the forest in x and y (goals on the edge stay inside)");
  p.add("inflation", &inflation_, 0.27).at_least(0.0).unit("m")
      .describe("grown into every obstacle when rasterising: cells touched by radius + inflation are "
                "occupied (0.27 m: the hummingbird's rotor tips)");
  p.add("resolution", &resolution_, std::vector<double>{1.0, 1.0, 0.2}).size(3).positive().unit("m")
      .describe("cell edge along x, y, z (the paper: 1 m cells, 0.2 m layers)");
  p.add("align_to_cells", &align_to_cells_, true)
      .describe("shift the grid so lattice cylinder axes lie at cell centres (one cell per cylinder at 1 m)");
  p.add("seed", &seed_, -1).at_least(-1)
      .describe("random layout: RNG seed; -1 uses the run seed");
  p.add("density", &density_, 0.0625).positive().unit("1/m^2")
      .describe("random layout: vertical cylinders per square metre (0.0625 = one per 4 x 4 m)");
  p.add("min_separation", &min_separation_, 2.0).at_least(0.0).unit("m")
      .describe("random layout: least distance between cylinder axes");
  p.add("clearance", &clearance_, 1.0).at_least(0.0).unit("m")
      .describe("random layout: free distance kept around the start, the goals and the landing column");
  p.add("outside", &outside_, std::string("free")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

bool ForestSource::on_validate(std::string* error) const {
  if (resolution_.size() != 3 || size_.size() != 3 || offset_.size() != 2) {
    *error = "size and resolution need 3 values, offset 2";
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (!(resolution_[i] > 0.0) || !std::isfinite(resolution_[i])) {
      *error = fmt::format("resolution[{}] = {} must be > 0; give the cell edge in metres, e.g. [1, 1, 0.2]", i, resolution_[i]);
      return false;
    }
  }
  if (2.0 * (radius_ + inflation_) >= spacing_ && layout_ == "grid") {
    *error = fmt::format("radius + inflation ({} m) closes the {} m gaps of the lattice; reduce inflation or increase spacing",
                         radius_ + inflation_, spacing_);
    return false;
  }
  for (double h : horizontal_heights_) {
    if (!(h >= 0.0 && h <= size_[2])) {
      *error = fmt::format("horizontal_heights: {} m is outside the forest height [0, {}]", h, size_[2]);
      return false;
    }
  }
  std::string why;
  if (!grid_geometry().IsValid(&why)) {
    *error = why;
    return false;
  }
  return true;
}

GridGeometry ForestSource::grid_geometry() const {
  GridGeometry g;
  for (int i = 0; i < 3; ++i) {
    const double r = resolution_[i];
    const double lo = i < 2 ? -margin_ : 0.0;
    const double hi = i < 2 ? size_[i] + margin_ : size_[i];
    double o = lo;
    if (i < 2 && align_to_cells_) {
      // Put lattice axes at cell centres: origin = offset - r * (k + 1/2) <= lo.
      const double k = std::ceil((offset_[i] - lo) / r - 0.5 - kEps);
      o = offset_[i] - r * (k + 0.5);
    }
    g.origin[i] = o;
    const double n = std::ceil((hi - o) / r - kEps);
    g.size[i] = n > 1e8 ? 100000000 : std::max(1, static_cast<int>(n));
    g.resolution[i] = r;
  }
  return g;
}

void ForestSource::build_lattice(std::vector<Cylinder>* out) const {
  const double top = size_[2];
  for (double y : lattice(offset_[1], spacing_, 0.0, size_[1]))
    for (double x : lattice(offset_[0], spacing_, 0.0, size_[0])) {
      Cylinder c;
      c.axis = 2;
      c.a = {x, y, 0.0};
      c.b = {x, y, top};
      c.radius = radius_;
      out->push_back(c);
    }
  if (mode_ != "3d") return;
  const int axis = horizontal_axis_ == "x" ? 0 : 1;
  const int lat = 1 - axis;
  for (double z : horizontal_heights_)
    for (double l : lattice(horizontal_offset_, spacing_, 0.0, size_[lat])) {
      Cylinder c;
      c.axis = axis;
      c.a[2] = c.b[2] = z;
      c.a[lat] = c.b[lat] = l;
      c.a[axis] = 0.0;
      c.b[axis] = size_[axis];
      c.radius = radius_;
      out->push_back(c);
    }
}

void ForestSource::build_random(const InitContext& ctx, std::vector<Cylinder>* out) const {
  std::mt19937_64 rng(seed_ >= 0 ? static_cast<std::uint64_t>(seed_) : ctx.seed);
  // Points to keep clear: start, goals, and the landing column under the last goal.
  std::vector<std::array<double, 3>> keep;
  std::array<double, 3> land_top{0, 0, 0}, land_bottom{0, 0, 0};
  bool landing = false;
  if (ctx.mission) {
    keep.push_back(ctx.mission->start_position);
    for (const auto& g : ctx.mission->goals) keep.push_back(g.position);
    double height = 0.0;
    if (landing_column(ctx, &height) && !ctx.mission->goals.empty()) {
      landing = true;
      land_top = ctx.mission->goals.back().position;
      land_bottom = land_top;
      land_bottom[2] = height;
    }
  }
  const double keep_r = radius_ + inflation_ + clearance_;
  const double top = size_[2];
  const int want = static_cast<int>(std::lround(density_ * size_[0] * size_[1]));
  for (int attempt = 0; attempt < 200 * want + 100 && static_cast<int>(out->size()) < want; ++attempt) {
    const double x = uniform(rng) * size_[0], y = uniform(rng) * size_[1];
    bool ok = true;
    for (const auto& k : keep) ok = ok && std::hypot(x - k[0], y - k[1]) >= keep_r;
    for (const auto& c : *out) ok = ok && std::hypot(x - c.a[0], y - c.a[1]) >= min_separation_;
    if (!ok) continue;
    Cylinder c;
    c.axis = 2;
    c.a = {x, y, 0.0};
    c.b = {x, y, top};
    c.radius = radius_;
    out->push_back(c);
  }
  if (static_cast<int>(out->size()) < want && logger())
    logger()->warn(fmt::format("{}: placed {} of {} random cylinders (min_separation/clearance too large)",
                               instance_name(), out->size(), want));
  if (mode_ != "3d") return;
  const int axis = horizontal_axis_ == "x" ? 0 : 1;
  const int lat = 1 - axis;
  const int per_layer = static_cast<int>(std::floor(size_[lat] / spacing_)) + 1;
  for (double z : horizontal_heights_) {
    std::vector<double> placed;
    for (int attempt = 0; attempt < 200 * per_layer && static_cast<int>(placed.size()) < per_layer; ++attempt) {
      const double l = uniform(rng) * size_[lat];
      Cylinder c;
      c.axis = axis;
      c.a[2] = c.b[2] = z;
      c.a[lat] = c.b[lat] = l;
      c.a[axis] = 0.0;
      c.b[axis] = size_[axis];
      c.radius = radius_;
      bool ok = true;
      for (double q : placed) ok = ok && std::fabs(q - l) >= min_separation_;
      for (const auto& k : keep) ok = ok && segment_distance(k, c.a, c.b) >= keep_r;
      if (landing) {  // the landing column must not cross it
        const double dl = std::fabs(land_top[lat] - l);
        const bool spans = z >= land_bottom[2] - keep_r && z <= land_top[2] + keep_r &&
                           land_top[axis] >= -keep_r && land_top[axis] <= size_[axis] + keep_r;
        ok = ok && !(spans && dl < keep_r);
      }
      if (!ok) continue;
      placed.push_back(l);
      out->push_back(c);
    }
  }
}

void ForestSource::check_mission(const InitContext& ctx) const {
  if (!ctx.mission) return;
  const GridGeometry& g = grid_.geometry();
  auto check = [&](const std::array<double, 3>& p, const std::string& what) {
    int ix, iy, iz;
    if (!grid_.world_to_index(p[0], p[1], p[2], &ix, &iy, &iz))
      throw PluginError(fmt::format("{} ({:g}, {:g}, {:g}) is outside the map {}; enlarge `margin` or `size`, or move it",
                                    what, p[0], p[1], p[2], extent_text(g)));
    if (grid_.at(ix, iy, iz) == Cell::kOccupied) {
      const double d = world_->obstacle_distance(p.data());
      const std::string where = d < 0.0 ? std::string("inside a cylinder")
                                        : fmt::format("{:.2f} m from the nearest cylinder", d);
      throw PluginError(fmt::format("{} ({:g}, {:g}, {:g}) lies in occupied cell ({}, {}, {}) ({}, inflation {:g} m); "
                                    "move it or change `offset`/`spacing`/`inflation`",
                                    what, p[0], p[1], p[2], ix, iy, iz, where, inflation_));
    }
  };
  check(ctx.mission->start_position, "start position");
  const auto& goals = ctx.mission->goals;
  for (std::size_t i = 0; i < goals.size(); ++i) check(goals[i].position, fmt::format("goal G{}", i + 1));
  double landing_height = 0.0;
  if (landing_column(ctx, &landing_height) && !goals.empty()) {
    // The vertical descent from the last goal to the landing height must be clear.
    const auto& top = goals.back().position;
    const double bottom = std::max(landing_height, g.origin[2]);
    const double step = 0.5 * g.resolution[2];
    for (double z = top[2]; z >= bottom - 1e-9; z -= step) {
      int ix, iy, iz;
      if (grid_.world_to_index(top[0], top[1], z, &ix, &iy, &iz) && grid_.at(ix, iy, iz) == Cell::kOccupied)
        throw PluginError(fmt::format("the landing below goal G{} ({:g}, {:g}) crosses occupied cell ({}, {}, {}) at "
                                      "z = {:.2f} m; move the last goal, set reference.params.land: false, or change "
                                      "`horizontal_offset`/`offset`",
                                      goals.size(), top[0], top[1], ix, iy, iz, z));
    }
  }
}

void ForestSource::on_init(const InitContext& ctx) {
  std::vector<Cylinder> cyl;
  if (layout_ == "random") build_random(ctx, &cyl);
  else build_lattice(&cyl);
  const GridGeometry g = grid_geometry();
  std::array<double, 6> bounds{g.origin[0], g.origin[1], g.origin[2],
                               g.origin[0] + g.size[0] * g.resolution[0],
                               g.origin[1] + g.size[1] * g.resolution[1],
                               g.origin[2] + g.size[2] * g.resolution[2]};
  world_ = std::make_unique<CylinderWorld>(std::move(cyl), bounds, 0.0);
  grid_.reset(g, Cell::kFree);
  grid_.set_outside(parse_outside(outside_));
  world_->rasterize(grid_, inflation_);
  grid_.clear_changes();
  check_mission(ctx);
  if (logger())
    logger()->info(fmt::format("{}: {} {} forest, {} cylinders, grid {} x {} x {} cells ({}), {} occupied",
                               ctx.instance, mode_, layout_, world_->cylinders().size(), g.size[0], g.size[1],
                               g.size[2], extent_text(g), grid_.count(Cell::kOccupied)));
}

void ForestSource::initialize(VoxelGrid& grid) {
  grid.reset(grid_.geometry(), Cell::kFree);
  grid.copy_from(grid_);
  grid.set_outside(grid_.outside());
}

}  // namespace maps
}  // namespace mppi
