// ground_truth: the fully observable case (FOC) - the controller's map is the world grid.
#include "basic.hpp"

namespace mppi {
namespace maps {

void GroundTruthSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("outside", &outside_, std::string("free")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

void GroundTruthSource::on_init(const InitContext& ctx) {
  parse_outside(outside_);
  world_ = ctx.world;
  if (!world_)
    throw PluginError("ground_truth copies the world grid but none was given; add a `world` map source "
                      "(e.g. forest or grid_file) to the pipeline");
}

void GroundTruthSource::initialize(VoxelGrid& grid) {
  grid.reset(world_->geometry(), Cell::kUnknown);
  grid.copy_from(*world_);
  grid.set_outside(parse_outside(outside_));
  seen_version_ = world_->version();
}

void GroundTruthSource::update(const MapUpdateInput& in, VoxelGrid& grid) {
  (void)in;
  if (world_->version() == seen_version_) return;
  grid.copy_from(*world_);  // same geometry: in place, records the changed runs
  seen_version_ = world_->version();
}

}  // namespace maps
}  // namespace mppi
