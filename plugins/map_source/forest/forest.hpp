// forest.hpp - the `forest` map source: the paper's obstacle fields.
//
// 2D world: vertical cylinders (radius 0.16 m) on a square lattice of 4 m in a
// 40 x 40 x 8.5 m forest. 3D world: the same plus horizontal cylinders at
// z = 3 m and 6 m. Or a random layout ("other forests"). It provides the
// ground-truth VoxelGrid and the exact geometry (CylinderWorld).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cylinder_world.hpp"
#include "../map_common.hpp"
#include "mppi/map_source.hpp"

namespace mppi {
namespace maps {

class ForestSource final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;
  const WorldGeometry* geometry() const override { return world_.get(); }

  /// The ground truth built by init (tests and tools).
  const VoxelGrid& grid() const { return grid_; }
  const CylinderWorld& world() const { return *world_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void build_lattice(std::vector<Cylinder>* out) const;
  void build_random(const InitContext& ctx, std::vector<Cylinder>* out) const;
  GridGeometry grid_geometry() const;
  void check_mission(const InitContext& ctx) const;

  // parameters
  std::string mode_;
  std::string layout_;
  std::vector<double> size_;
  double spacing_ = 4.0;
  double radius_ = 0.16;
  std::vector<double> offset_;
  std::string horizontal_axis_;
  std::vector<double> horizontal_heights_;
  double horizontal_offset_ = 0.0;
  double margin_ = 1.0;
  double inflation_ = 0.27;
  std::vector<double> resolution_;
  bool align_to_cells_ = true;
  int seed_ = -1;
  double density_ = 0.0625;
  double min_separation_ = 2.0;
  double clearance_ = 1.0;
  std::string outside_;

  VoxelGrid grid_;
  std::unique_ptr<CylinderWorld> world_;
};


}  // namespace maps
}  // namespace mppi
