// `empty` map source: an all-free grid of the declared size, resolution and origin.
#pragma once

#include <string>
#include <vector>

#include "mppi/map_source.hpp"

namespace mppi::plugins {

class EmptyMap final : public MapSource {
 public:
  void initialize(VoxelGrid& grid) override;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext&) override;

 private:
  bool make_geometry(GridGeometry* g, std::string* error) const;
  Cell outside_cell() const;

  std::vector<int> size_{100, 100, 50};
  std::vector<double> resolution_{1.0, 1.0, 0.2};
  std::vector<double> origin_{-50.0, -50.0, 0.0};
  std::string outside_ = "free";
  GridGeometry geometry_;
};

}  // namespace mppi::plugins
