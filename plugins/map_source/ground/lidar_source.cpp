// `lidar` map source (ground_maps.hpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "../map_common.hpp"
#include "ground_maps.hpp"
#include "mppi/mission.hpp"
#include "mppi/philox.hpp"

namespace mppi {
namespace maps {

namespace gw = ground_world;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kNoiseTag = 0x4C494452u;  // "LIDR"

/// Sphere tracing along a ray with WorldGeometry::distance() at height z: the
/// first point closer than `eps` to a surface, +infinity beyond max_range.
double sphere_trace(const WorldGeometry& g, double x, double y, double z, double dx, double dy, double max_range) {
  const double eps = 1e-4;
  double t = 0.0;
  for (int i = 0; i < 100000 && t <= max_range; ++i) {
    const double p[3] = {x + t * dx, y + t * dy, z};
    const double d = g.distance(p);
    if (!(d > eps)) return t;
    t += d;
  }
  return kInf;
}
}  // namespace

void LidarSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("beams", &beams_, 360).range(1, 100000).describe("rays per scan");
  p.add("fov", &fov_, 6.283185307179586).range(1e-6, 6.283185307179586).unit("rad")
      .describe("field of view, centred on the sensor's x axis (2 pi: all around)");
  p.add("min_range", &min_range_, 0.05).at_least(0.0).unit("m").describe("nearest detectable return");
  p.add("max_range", &max_range_, 10.0).positive().unit("m")
      .describe("farthest return; a beam with nothing within it clears the cells up to it");
  p.add("noise", &noise_, 0.0).at_least(0.0).unit("m")
      .describe("Gaussian range noise (standard deviation) on returns, seeded per beam and scan");
  p.add("mount", &mount_, std::vector<double>{0.0, 0.0, 0.0}).size(3)
      .describe("sensor pose [x, y, yaw] in the robot frame [m, m, rad]");
  p.add("seed", &seed_, -1).at_least(-1).describe("noise stream; -1 uses the run seed");
  p.add("period", &period_, 0.0).at_least(0.0).unit("s")
      .describe("least time between scans (0: a scan every control cycle)");
  p.add("height", &height_, 0.3).unit("m")
      .describe("sensor height, for worlds without planar queries (sphere tracing through distance())");
  p.add("initial_free_radius", &initial_free_radius_, 0.0).at_least(0.0).unit("m")
      .describe("cells within this distance of the start are free before the first scan (the robot stands there)");
  p.add("outside", &outside_, std::string("unknown")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

bool LidarSource::on_validate(std::string* error) const {
  if (!(min_range_ < max_range_)) {
    *error = fmt::format("min_range ({:g} m) must be below max_range ({:g} m)", min_range_, max_range_);
    return false;
  }
  return true;
}

void LidarSource::on_init(const InitContext& ctx) {
  parse_outside(outside_);
  world_grid_ = ctx.world;
  geometry_ = ctx.geometry;
  if (!world_grid_ || !geometry_)
    throw PluginError("lidar casts rays against the world's exact geometry but the world has none; use a `world` "
                      "map source with geometry (ground_world, or forest)");
  planar_ = geometry_->planar();
  std::string why;
  if (!gw::ScanMapper::check_grid(*world_grid_, &why))
    throw PluginError(fmt::format("lidar maps one-layer grids but the world grid has {} layers; use a ground world "
                                  "(ground_world)", world_grid_->nz()));
  gw::LidarParams lp;
  lp.beams = beams_;
  lp.fov = fov_;
  lp.min_range = min_range_;
  lp.max_range = max_range_;
  lp.noise_stddev = noise_;
  lp.mount = gw::Pose2{mount_[0], mount_[1], mount_[2]};
  noise_seed_ = seed_ >= 0 ? static_cast<std::uint64_t>(seed_) : ctx.seed;
  lp.seed = noise_seed_;
  if (!lidar_.configure(lp, &why)) throw PluginError(why);
  ranges_.assign(static_cast<std::size_t>(beams_), static_cast<float>(kInf));
  if (ctx.mission) start_ = ctx.mission->start_position;
}

void LidarSource::initialize(VoxelGrid& grid) {
  grid.reset(world_grid_->geometry(), Cell::kUnknown);
  grid.set_outside(parse_outside(outside_));
  if (initial_free_radius_ > 0.0) {
    const GridGeometry& g = grid.geometry();
    for (int iy = 0; iy < g.size[1]; ++iy)
      for (int ix = 0; ix < g.size[0]; ++ix) {
        const auto c = grid.center(ix, iy, 0);
        if (std::hypot(c[0] - start_[0], c[1] - start_[1]) <= initial_free_radius_) grid.set(ix, iy, 0, Cell::kFree);
      }
  }
  scans_ = 0;
  last_scan_time_ = -kInf;
  freed_ = occupied_ = 0;
}

void LidarSource::scan(const gw::Pose2& robot, std::uint64_t index) {
  const gw::Pose2 s = lidar_.sensor_pose(robot);
  std::uint32_t key[2];
  philox::make_key(noise_seed_, key);
  for (int b = 0; b < beams_; ++b) {
    const double a = s.yaw + lidar_.beam_angle(b);
    const double dx = std::cos(a), dy = std::sin(a);
    double r = planar_ ? planar_->ray_cast(s.x, s.y, dx, dy, max_range_)
                       : sphere_trace(*geometry_, s.x, s.y, height_, dx, dy, max_range_);
    if (r > max_range_) r = kInf;
    if (std::isfinite(r) && noise_ > 0.0) {
      const std::uint32_t ctr[4] = {static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(index),
                                    static_cast<std::uint32_t>(index >> 32), kNoiseTag};
      std::uint32_t out[4];
      philox::philox4x32_10(ctr, key, out);
      float z0, z1;
      philox::box_muller(philox::uniform_from_bits(out[0]), philox::uniform_from_bits(out[1]), &z0, &z1);
      r = std::clamp(r + noise_ * static_cast<double>(z0), min_range_, max_range_);
    }
    if (std::isfinite(r) && r < min_range_) r = -kInf;
    ranges_[static_cast<std::size_t>(b)] = static_cast<float>(r);
  }
}

void LidarSource::update(const MapUpdateInput& in, VoxelGrid& grid) {
  if (grid.cell_count() != world_grid_->cell_count()) return;  // not initialised by us
  if (scans_ > 0 && in.time - last_scan_time_ < period_ - 1e-9) return;
  const gw::Pose2 robot{in.position[0], in.position[1], in.yaw};
  if (!std::isfinite(robot.x) || !std::isfinite(robot.y) || !std::isfinite(robot.yaw)) return;
  scan(robot, scans_);
  gw::ScanMapper::Stats st;
  std::string why;
  if (!mapper_.integrate(lidar_, robot, ranges_.data(), &grid, &st, &why)) throw PluginError(why);
  freed_ += st.freed;
  occupied_ += st.occupied;
  ++scans_;
  last_scan_time_ = in.time;
}

std::vector<Metric> LidarSource::metrics() const {
  return {{"lidar_scans", static_cast<double>(scans_)},
          {"lidar_cells_freed", static_cast<double>(freed_)},
          {"lidar_cells_occupied", static_cast<double>(occupied_)}};
}

}  // namespace maps
}  // namespace mppi
