// `empty` map source (empty_map.hpp).
#include "empty_map.hpp"

namespace mppi::plugins {

void EmptyMap::initialize(VoxelGrid& grid) {
  grid.reset(geometry_, Cell::kFree);
  grid.set_outside(outside_cell());
}

void EmptyMap::on_declare_parameters(ParameterDeclarer& p) {
  p.add("size", &size_, std::vector<int>{100, 100, 50})
      .size(3).range(1, 100000)
      .describe("number of cells along x, y and z");
  p.add("resolution", &resolution_, std::vector<double>{1.0, 1.0, 0.2})
      .size(3).greater_than(0.0).unit("m")
      .describe("cell edge along x, y and z");
  p.add("origin", &origin_, std::vector<double>{-50.0, -50.0, 0.0})
      .size(3).unit("m")
      .describe("world position of the grid's minimum corner");
  p.add("outside", &outside_, std::string("free"))
      .choices({"free", "occupied", "unknown"})
      .describe("what a lookup outside the grid returns");
}

bool EmptyMap::on_validate(std::string* error) const {
  GridGeometry g;  // sizes, resolutions, origin and the cell-count limit
  return make_geometry(&g, error);
}

void EmptyMap::on_init(const InitContext&) {
  std::string why;
  if (!make_geometry(&geometry_, &why)) throw PluginError(why);
}

bool EmptyMap::make_geometry(GridGeometry* g, std::string* error) const {
  if (size_.size() != 3 || resolution_.size() != 3 || origin_.size() != 3) {
    *error = "size, resolution and origin need three values each (x, y, z)";
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    g->size[i] = size_[i];
    g->resolution[i] = resolution_[i];
    g->origin[i] = origin_[i];
  }
  return g->IsValid(error);
}

Cell EmptyMap::outside_cell() const {
  if (outside_ == "occupied") return Cell::kOccupied;
  if (outside_ == "unknown") return Cell::kUnknown;
  return Cell::kFree;
}

}  // namespace mppi::plugins
