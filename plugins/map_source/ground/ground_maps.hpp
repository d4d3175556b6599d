// ground_maps.hpp - map sources of ground-robot scenarios (one library).
//
//  * `ground_world` (world role): the ground truth. An exact World2D from an
//    obstacle file, a seeded random forest or a map_server map (each
//    occupied cell an exact square obstacle, runs of cells merged into
//    boxes), rasterised into a one-layer VoxelGrid; geometry() hands the
//    exact world (WorldGeometry + PlanarGeometry) to the simulator and to
//    the `lidar` source.
//  * `lidar` (map role): the partially observable map. It starts unknown;
//    every cycle a simulated 2D LiDAR scan from the current pose against the
//    exact world is integrated into the controller's grid through
//    VoxelGrid::set() (cells a beam crosses become free, the cell of a
//    return occupied).
// The fully observable case uses the core's `ground_truth` source (a copy of
// the world grid, any number of layers).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mppi/ground_world/lidar.hpp"
#include "mppi/ground_world/world2d.hpp"
#include "mppi/map_source.hpp"
#include "planar_world.hpp"

namespace mppi {
namespace maps {

class GroundWorldSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  const WorldGeometry* geometry() const override { return world_.get(); }
  std::vector<Metric> metrics() const override;

  // ---- for tests and tools ----
  const VoxelGrid& grid() const { return grid_; }
  const ground_world::World2D& world() const { return world_->world(); }
  std::size_t trees() const { return trees_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void load_file(const InitContext& ctx, ground_world::World2D* w) const;
  void build_forest(const InitContext& ctx, ground_world::World2D* w);
  void load_map(const InitContext& ctx, ground_world::World2D* w) const;
  void check_mission(const InitContext& ctx) const;

  // parameters
  std::string source_;
  std::string file_;
  std::vector<double> area_;
  double density_ = 0.1;
  std::vector<double> radius_;
  double min_gap_ = 0.0;
  int seed_ = -1;
  double keep_out_ = 1.0;
  std::vector<double> bounds_;
  std::string walls_;
  std::string unknown_;
  double resolution_ = 0.1;
  double margin_ = -1.0;
  double inflation_ = 0.0;
  std::string raster_;
  std::string outside_;

  std::unique_ptr<PlanarWorld> world_;
  VoxelGrid grid_;
  std::size_t trees_ = 0;
};

class LidarSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  void update(const MapUpdateInput& in, VoxelGrid& grid) override;
  std::vector<Metric> metrics() const override;

  // ---- for tests and tools ----
  const ground_world::Lidar2D& lidar() const { return lidar_; }
  const std::vector<float>& ranges() const { return ranges_; }
  std::uint64_t scans() const { return scans_; }
  /// One scan from `robot` into ranges() (scan number `index` of the noise).
  void scan(const ground_world::Pose2& robot, std::uint64_t index);

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  // parameters
  int beams_ = 360;
  double fov_ = 6.283185307179586;
  double min_range_ = 0.05;
  double max_range_ = 10.0;
  double noise_ = 0.0;
  std::vector<double> mount_;
  int seed_ = -1;
  double period_ = 0.0;
  double height_ = 0.3;
  double initial_free_radius_ = 0.0;
  std::string outside_;

  const WorldGeometry* geometry_ = nullptr;
  const PlanarGeometry* planar_ = nullptr;
  const VoxelGrid* world_grid_ = nullptr;
  std::array<double, 3> start_{0, 0, 0};
  ground_world::Lidar2D lidar_;
  ground_world::ScanMapper mapper_;
  std::uint64_t noise_seed_ = 0;
  std::vector<float> ranges_;
  std::uint64_t scans_ = 0;
  double last_scan_time_ = -1e300;
  std::size_t freed_ = 0, occupied_ = 0;
};

}  // namespace maps
}  // namespace mppi
