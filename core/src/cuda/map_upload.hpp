// map_upload.hpp - the controller's voxel map on the device (DeviceBatch::map):
// uploaded whole at creation, then only the cells that changed, when the
// optimizer is told (Optimizer::map_changed()).
#pragma once

#include <cuda_runtime.h>

#include <cstdint>
#include <string>

#include "cuda/cuda_check.hpp"
#include "cuda/device_buffer.hpp"
#include "mppi/cuda.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi::cuda_backend {

class DeviceMapCopy {
 public:
  /// Allocates and uploads the whole grid, then clears its change list
  /// (nothing for a null or empty map).
  bool create(VoxelGrid* map, const CudaCheck& check, std::string* error);
  /// The grid as the device sees it (cells null without a map).
  void describe(DeviceMap* out) const;
  /// Uploads, on `stream`, one span covering every changed range of the
  /// grid (all of it when all_dirty()), then clears the change list. False
  /// (nothing uploaded) when the grid's cell count changed since create():
  /// the device copy keeps the old grid.
  bool upload_changes(cudaStream_t stream);

 private:
  VoxelGrid* map_ = nullptr;
  DeviceBuffer<std::int8_t> cells_;
  std::size_t cells_count_ = 0;
};

}  // namespace mppi::cuda_backend
