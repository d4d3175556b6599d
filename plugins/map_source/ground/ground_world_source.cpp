// `ground_world` map source (ground_maps.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <utility>

#include <fmt/format.h>

#include "../map_common.hpp"
#include "ground_maps.hpp"
#include "mppi/costmap2d/map_io.hpp"
#include "mppi/ground_world/forest.hpp"
#include "mppi/ground_world/obstacle_file.hpp"
#include "mppi/ground_world/rasterize.hpp"
#include "mppi/mission.hpp"

namespace mppi {
namespace maps {

namespace gw = ground_world;

namespace {
std::string resolve(const InitContext& ctx, const std::string& path) {
  std::filesystem::path p(path);
  if (p.is_relative() && !ctx.config_dir.empty()) p = std::filesystem::path(ctx.config_dir) / p;
  return p.string();
}
gw::Rect rect_of(const std::vector<double>& v) { return gw::Rect{v[0], v[1], v[2], v[3]}; }
}  // namespace

void GroundWorldSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("source", &source_, std::string("forest")).choices({"forest", "file", "map"})
      .describe("forest: a seeded random forest of round trunks; file: an obstacle YAML file (circles, boxes, "
                "polygons, forests; docs/ground_world.md); map: a map_server map (YAML + PGM/PNG), every "
                "occupied cell an exact square obstacle");
  p.add("file", &file_, std::string(""))
      .describe("source file or map: the obstacle YAML or the map_server YAML (relative to the config's folder)");
  p.add("area", &area_, std::vector<double>{0.0, -10.0, 40.0, 10.0}).size(4).unit("m")
      .describe("forest: [min_x, min_y, max_x, max_y] where the trunk centres lie");
  p.add("density", &density_, 0.1).at_least(0.0).unit("1/m^2").describe("forest: trees per square metre of area");
  p.add("radius", &radius_, std::vector<double>{0.15, 0.3}).size(2).positive().unit("m")
      .describe("forest: [min, max] trunk radius, drawn uniformly");
  p.add("min_gap", &min_gap_, 0.0).at_least(0.0).unit("m").describe("forest: least free distance between two trunks");
  p.add("seed", &seed_, -1).at_least(-1).describe("forest: generator seed; -1 uses the run seed");
  p.add("keep_out", &keep_out_, 1.0).at_least(0.0).unit("m")
      .describe("forest: radius of the discs around the mission's start and goals that no trunk enters");
  p.add("bounds", &bounds_, std::vector<double>{}).size_range(0, 4).unit("m")
      .describe("[min_x, min_y, max_x, max_y] of the world (empty: the obstacle file's bounds, the map's extent, "
                "or none); with walls: wall, leaving them is a collision");
  p.add("walls", &walls_, std::string("free")).choices({"free", "wall"})
      .describe("what lies outside `bounds`: free space or a wall (an obstacle)");
  p.add("unknown", &unknown_, std::string("occupied")).choices({"occupied", "free"})
      .describe("map: what unknown cells (-1) of the map are in the ground truth");
  p.add("resolution", &resolution_, 0.0).at_least(0.0).unit("m")
      .describe("cell edge of the grid; 0: the map's resolution (source map), else 0.1 m");
  p.add("margin", &margin_, -1.0).at_least(-1.0).unit("m")
      .describe("free space the grid extends beyond the world's extent, the start and the goals; -1: 0 for a map "
                "without `bounds` (its cells stay the grid's), else 1 m");
  p.add("inflation", &inflation_, 0.0).at_least(0.0).unit("m")
      .describe("grown into every obstacle when rasterising (0: the exact shapes; costmap critics inflate themselves)");
  p.add("raster", &raster_, std::string("center")).choices({"center", "conservative"})
      .describe("center: a cell is occupied when its centre is in an obstacle; conservative: when it overlaps one");
  p.add("outside", &outside_, std::string("free")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

bool GroundWorldSource::on_validate(std::string* error) const {
  if (source_ != "forest" && file_.empty()) {
    *error = fmt::format("source {} needs `file`: the path of the {}", source_,
                         source_ == "file" ? "obstacle YAML file" : "map_server YAML file");
    return false;
  }
  if (source_ == "forest") {
    if (radius_.size() == 2 && radius_[0] > radius_[1]) {
      *error = fmt::format("radius [{:g}, {:g}]: the minimum is above the maximum; give [min, max]", radius_[0],
                           radius_[1]);
      return false;
    }
    if (area_.size() == 4 && !(area_[0] < area_[2] && area_[1] < area_[3])) {
      *error = fmt::format("area [{:g}, {:g}, {:g}, {:g}] is empty; give [min_x, min_y, max_x, max_y] with min < max",
                           area_[0], area_[1], area_[2], area_[3]);
      return false;
    }
  }
  if (!bounds_.empty() && (bounds_.size() != 4 || !(bounds_[0] < bounds_[2] && bounds_[1] < bounds_[3]))) {
    *error = "bounds: give 4 values [min_x, min_y, max_x, max_y] with min < max, or leave it empty";
    return false;
  }
  if (walls_ == "wall" && bounds_.empty() && source_ == "forest") {
    *error = "walls: wall needs `bounds` with the forest source; set bounds: [min_x, min_y, max_x, max_y]";
    return false;
  }
  return true;
}

void GroundWorldSource::load_file(const InitContext& ctx, gw::World2D* w) const {
  std::string why;
  if (!gw::load_obstacle_file(resolve(ctx, file_), w, &why)) throw PluginError(why);
}

void GroundWorldSource::build_forest(const InitContext& ctx, gw::World2D* w) {
  gw::ForestParams fp;
  fp.area = rect_of(area_);
  fp.density = density_;
  fp.r_min = radius_[0];
  fp.r_max = radius_[1];
  fp.min_gap = min_gap_;
  fp.seed = seed_ >= 0 ? static_cast<std::uint64_t>(seed_) : ctx.seed;
  if (ctx.mission && keep_out_ > 0.0) {
    fp.keep_out.push_back({{ctx.mission->start_position[0], ctx.mission->start_position[1]}, keep_out_});
    for (const auto& g : ctx.mission->goals) fp.keep_out.push_back({{g.position[0], g.position[1]}, keep_out_});
  }
  gw::Forest forest;
  std::string why;
  if (!gw::generate_forest(fp, &forest, &why)) throw PluginError(why);
  gw::add_forest(forest, w);
  trees_ = forest.trees.size();
}

void GroundWorldSource::load_map(const InitContext& ctx, gw::World2D* w) const {
  costmap2d::OccupancyMap map;
  std::string why;
  const std::string path = resolve(ctx, file_);
  if (!costmap2d::load_occupancy_map(path, &map, &why)) throw PluginError(why);
  const double r = map.meta.resolution, yaw = map.meta.origin[2];
  const double c = std::cos(yaw), s = std::sin(yaw), ox = map.meta.origin[0], oy = map.meta.origin[1];
  const bool unknown_occupied = unknown_ == "occupied";
  auto occupied = [&](int ix, int iy) {
    const int v = map.data[static_cast<std::size_t>(iy) * map.width + ix];
    return v < 0 ? unknown_occupied : v >= 65;
  };
  // Runs of occupied cells per row; a run with the same columns as one in the
  // row below extends it, so rectangles of cells become one box.
  struct Open { int x0, x1, y0, y1; };
  std::map<std::pair<int, int>, Open> open;
  std::vector<Open> done;
  for (int iy = 0; iy < map.height; ++iy) {
    std::map<std::pair<int, int>, Open> next;
    for (int ix = 0; ix < map.width;) {
      if (!occupied(ix, iy)) { ++ix; continue; }
      int x1 = ix;
      while (x1 < map.width && occupied(x1, iy)) ++x1;
      const auto key = std::make_pair(ix, x1);
      auto it = open.find(key);
      if (it != open.end()) {
        Open o = it->second;
        o.y1 = iy + 1;
        next[key] = o;
        open.erase(it);
      } else {
        next[key] = Open{ix, x1, iy, iy + 1};
      }
      ix = x1;
    }
    for (const auto& kv : open) done.push_back(kv.second);
    open.swap(next);
  }
  for (const auto& kv : open) done.push_back(kv.second);
  for (const Open& o : done) {
    const double lx = 0.5 * (o.x0 + o.x1) * r, ly = 0.5 * (o.y0 + o.y1) * r;
    gw::Box b;
    b.center = {ox + c * lx - s * ly, oy + s * lx + c * ly};
    b.size = {(o.x1 - o.x0) * r, (o.y1 - o.y0) * r};
    b.yaw = yaw;
    if (w->add_box(b, &why) == gw::World2D::kNone) throw PluginError(fmt::format("{}: {}", path, why));
  }
  w->build_index();  // a map holds many boxes: the queries visit only nearby ones
  if (bounds_.empty() && std::fabs(yaw) < 1e-12) {
    if (!w->set_bounds(gw::Rect{ox, oy, ox + map.width * r, oy + map.height * r},
                       walls_ == "wall" ? gw::Outside::kWall : gw::Outside::kFree, &why))
      throw PluginError(fmt::format("{}: {}", path, why));
  }
}

void GroundWorldSource::check_mission(const InitContext& ctx) const {
  if (!ctx.mission) return;
  auto check = [&](const std::array<double, 3>& p, const std::string& what) {
    if (!grid_.contains_point(p[0], p[1], 0.0))
      throw PluginError(fmt::format("{} ({:g}, {:g}) is outside the map {}; enlarge `bounds`/`margin` or move it",
                                    what, p[0], p[1], extent_text(grid_.geometry())));
    const auto near = world_->world().nearest({p[0], p[1]});
    if (near.distance <= 0.0)
      throw PluginError(fmt::format("{} ({:g}, {:g}) lies inside obstacle {} of the world; move it, or raise "
                                    "`keep_out` (forest)",
                                    what, p[0], p[1], near.obstacle));
  };
  check(ctx.mission->start_position, "start position");
  for (std::size_t i = 0; i < ctx.mission->goals.size(); ++i)
    check(ctx.mission->goals[i].position, fmt::format("goal G{}", i + 1));
}

void GroundWorldSource::on_init(const InitContext& ctx) {
  const Cell outside = parse_outside(outside_);
  gw::World2D w;
  trees_ = 0;
  double resolution = resolution_ > 0.0 ? resolution_ : 0.1;
  if (source_ == "file") {
    load_file(ctx, &w);
  } else if (source_ == "forest") {
    build_forest(ctx, &w);
  } else {
    load_map(ctx, &w);
    if (resolution_ <= 0.0) {
      costmap2d::MapMetadata meta;
      std::string why;
      if (costmap2d::load_map_yaml(resolve(ctx, file_), &meta, &why)) resolution = meta.resolution;
    }
  }
  std::string why;
  if (!bounds_.empty() &&
      !w.set_bounds(rect_of(bounds_), walls_ == "wall" ? gw::Outside::kWall : gw::Outside::kFree, &why))
    throw PluginError("bounds: " + why);
  // The grid: the world's extent (the forest's area), the start and the goals, plus the margin.
  gw::Rect r = w.extent();
  if (source_ == "forest" && !w.has_bounds()) {
    const gw::Rect a = rect_of(area_);
    r = w.size() == 0 ? a : gw::Rect{std::min(r.min_x, a.min_x), std::min(r.min_y, a.min_y),
                                     std::max(r.max_x, a.max_x), std::max(r.max_y, a.max_y)};
  }
  bool have = w.size() > 0 || w.has_bounds() || source_ == "forest";
  auto include = [&](double x, double y) {
    if (!have) {
      r = gw::Rect{x, y, x, y};
      have = true;
    }
    r.min_x = std::min(r.min_x, x);
    r.min_y = std::min(r.min_y, y);
    r.max_x = std::max(r.max_x, x);
    r.max_y = std::max(r.max_y, y);
  };
  if (ctx.mission) {
    include(ctx.mission->start_position[0], ctx.mission->start_position[1]);
    for (const auto& g : ctx.mission->goals) include(g.position[0], g.position[1]);
  }
  if (!have) r = gw::Rect{-1.0, -1.0, 1.0, 1.0};
  const double m = margin_ >= 0.0 ? margin_ : (source_ == "map" && bounds_.empty() ? 0.0 : 1.0);
  r = gw::Rect{r.min_x - m, r.min_y - m, r.max_x + m, r.max_y + m};
  if (!(r.max_x > r.min_x)) r.max_x = r.min_x + resolution;
  if (!(r.max_y > r.min_y)) r.max_y = r.min_y + resolution;
  GridGeometry g;
  if (!gw::grid_geometry_for(r, resolution, &g, &why)) throw PluginError(why);
  grid_.reset(g, Cell::kFree);
  grid_.set_outside(outside);
  gw::RasterOptions ro;
  ro.mode = raster_ == "conservative" ? gw::RasterMode::kConservative : gw::RasterMode::kCenter;
  ro.inflation = inflation_;
  if (!gw::rasterize(w, ro, &grid_, &why)) throw PluginError(why);
  grid_.clear_changes();
  world_ = std::make_unique<PlanarWorld>(std::move(w));
  check_mission(ctx);
  if (logger())
    logger()->info(fmt::format("{}: {} world, {} obstacles{}, grid {} x {} cells of {:g} m ({}), {} occupied",
                               ctx.instance, source_, world_->world().size(),
                               source_ == "forest" ? fmt::format(" ({} trees)", trees_) : std::string(),
                               g.size[0], g.size[1], resolution, extent_text(g), grid_.count(Cell::kOccupied)));
}

void GroundWorldSource::initialize(VoxelGrid& grid) {
  grid.reset(grid_.geometry(), Cell::kFree);
  grid.copy_from(grid_);
  grid.set_outside(grid_.outside());
}

std::vector<Metric> GroundWorldSource::metrics() const {
  return {{"world_obstacles", static_cast<double>(world_ ? world_->world().size() : 0)},
          {"world_occupied_cells", static_cast<double>(grid_.count(Cell::kOccupied))}};
}

}  // namespace maps
}  // namespace mppi
