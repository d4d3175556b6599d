#include "cuda/map_upload.hpp"

#include <algorithm>

namespace mppi::cuda_backend {

bool DeviceMapCopy::create(VoxelGrid* map, const CudaCheck& check, std::string* error) {
  if (!map || map->cell_count() == 0) return true;
  if (!cells_.allocate(map->cell_count(), "voxel map", check.sizes(), error)) return false;
  map_ = map;
  cells_count_ = map->cell_count();
  if (!check(cudaMemcpy(cells_.get(), map->data(), cells_count_, cudaMemcpyHostToDevice), "uploading the map",
             error))
    return false;
  map->clear_changes();
  return true;
}

void DeviceMapCopy::describe(DeviceMap* out) const {
  if (!cells_.get()) return;
  const GridGeometry& g = map_->geometry();
  out->cells = cells_.get();
  for (int a = 0; a < 3; ++a) {
    out->size[a] = g.size[a];
    out->origin[a] = static_cast<float>(g.origin[a]);
    out->inv_resolution[a] = static_cast<float>(1.0 / g.resolution[a]);
  }
  out->outside = static_cast<std::int8_t>(map_->outside());
}

// One span covering every changed range (the grid is small; one copy beats many).
bool DeviceMapCopy::upload_changes(cudaStream_t stream) {
  if (!cells_.get() || !map_) return true;
  VoxelGrid& m = *map_;
  if (m.cell_count() != cells_count_) return false;
  if (m.all_dirty()) {
    cudaMemcpyAsync(cells_.get(), m.data(), cells_count_, cudaMemcpyHostToDevice, stream);
  } else if (!m.changes().empty()) {
    std::size_t lo = cells_count_, hi = 0;
    for (const auto& r : m.changes()) {
      lo = std::min(lo, r.first);
      hi = std::max(hi, r.last);
    }
    if (hi >= cells_count_) hi = cells_count_ - 1;
    if (lo <= hi) cudaMemcpyAsync(cells_.get() + lo, m.data() + lo, hi - lo + 1, cudaMemcpyHostToDevice, stream);
  } else {
    return true;
  }
  m.clear_changes();
  return true;
}

}  // namespace mppi::cuda_backend
