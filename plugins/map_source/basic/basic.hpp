// basic.hpp - map sources of the `mppi_map_source_basic` library:
//  * ground_truth  (FOC) copies the world grid once, and again whenever it changes;
//  * fov_observer  (POC) starts all unknown and copies the world cells inside
//                  a field-of-view mask around the vehicle every cycle;
//  * grid_file     loads a saved MPPIGRID file or an OctoMap .bt file.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "../map_common.hpp"
#include "mppi/map_source.hpp"
#include "mppi/world/geometry.hpp"

namespace mppi {
namespace maps {

class GroundTruthSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  void update(const MapUpdateInput& in, VoxelGrid& grid) override;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  void on_init(const InitContext& ctx) override;

 private:
  std::string outside_;
  const VoxelGrid* world_ = nullptr;
  std::uint64_t seen_version_ = 0;
};

class FovObserverSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  void update(const MapUpdateInput& in, VoxelGrid& grid) override;

  /// Mask size in cells / layers after unit conversion (valid after init).
  std::array<int, 3> mask_cells() const { return mask_; }
  /// Orientation used by the last update [rad].
  double last_angle() const { return last_angle_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  double orientation(const MapUpdateInput& in);

  std::vector<double> fov_;
  std::string units_;
  std::string anchor_;
  std::string orientation_;
  std::string outside_;

  const VoxelGrid* world_ = nullptr;
  std::array<int, 3> mask_{0, 0, 0};
  enum class Rule { kGoalAngle, kBearing, kYaw };
  Rule rule_ = Rule::kGoalAngle;
  bool forward_ = true;
  // goal_angle bookkeeping: the goal the current leg starts from
  bool have_leg_ = false;
  int leg_goal_index_ = -1;
  std::array<double, 3> leg_from_{0, 0, 0};
  std::array<double, 3> leg_to_{0, 0, 0};
  std::array<double, 3> start_{0, 0, 0};
  bool have_start_ = false;
  double last_angle_ = 0.0;
};

/// Exact geometry of a grid's occupied cells (boxes) plus a ground plane.
class OccupiedCellsGeometry final : public WorldGeometry {
 public:
  OccupiedCellsGeometry(const VoxelGrid& grid, double ground);
  double distance(const double* p) const override;
  std::array<double, 6> bounds() const override { return bounds_; }
  /// "box x0 y0 z0 x1 y1 z1" per occupied cell, then "ground z".
  std::vector<std::string> primitives() const override;
  std::size_t box_count() const { return boxes_.size(); }

 private:
  std::vector<std::array<float, 3>> boxes_;  ///< min corners
  std::array<double, 3> size_{0, 0, 0};
  std::array<double, 6> bounds_{};
  double ground_ = 0.0;
};

class GridFileSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  const WorldGeometry* geometry() const override { return geometry_.get(); }
  const VoxelGrid& grid() const { return grid_; }

  /// Reads an OctoMap .bt file into *out (grid of `resolution`, or the
  /// tree's when empty); unobserved space becomes `unobserved`.
  static bool load_octomap(const std::string& path, const std::vector<double>& resolution,
                           Cell unobserved, VoxelGrid* out, std::string* error);

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  std::string path_;
  std::string format_;
  std::vector<double> resolution_;
  std::vector<int> size_;
  std::string unobserved_;
  double ground_height_ = 0.0;
  std::string outside_;
  VoxelGrid grid_;
  std::unique_ptr<OccupiedCellsGeometry> geometry_;
};

}  // namespace maps
}  // namespace mppi
