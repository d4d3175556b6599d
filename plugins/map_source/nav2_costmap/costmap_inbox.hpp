// costmap_inbox.hpp - received Nav2 costmaps (nav2_msgs/Costmap with
// CostmapUpdate, or nav_msgs/OccupancyGrid) checked and written into a
// one-layer occupancy grid of fixed geometry: the part of the `nav2_costmap`
// map source that knows no DDS (tests and the fuzz target use it directly).
//
// Cells: a Costmap value >= lethal_cost (default 253, Nav2's inscribed and
// lethal) is occupied, 255 (NO_INFORMATION) unknown, else free; an
// OccupancyGrid value >= lethal_occupancy (default 99, what Nav2's costmap
// topic makes of 253) is occupied, -1 unknown, else free. The obstacle
// critics inflate the occupied cells themselves.
//
// Geometry: the received map must have the grid's resolution (within 1e-4
// relative: Nav2's is a float32), an origin on the grid's cell lattice
// (within 1e-3 cell), no rotation, and the configured frame; its cells that
// fall inside the grid are written, the others ignored (a rolling local
// costmap moves inside a larger fixed grid; cells it leaves keep their last
// value). An update patches a window of the last full map.
//
// Refused (false + one line, counted): size_x * size_y != data size, zero
// sizes, a NaN or infinite origin or resolution, another resolution,
// a rotated or off-lattice origin, an unknown frame, an update before any
// full map or outside it.
//
// Threads: accept_*() from one receiving thread, apply() from the control
// thread; they share one mutex (apply() only tries it: a busy inbox waits
// for the next cycle).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace maps {

struct ReceivedCostmap {
  std::string frame_id;
  double resolution = 0.0;
  std::uint32_t size_x = 0, size_y = 0;
  double origin_x = 0.0, origin_y = 0.0;
  std::array<double, 4> origin_rotation{0, 0, 0, 1};  ///< x, y, z, w
  const std::uint8_t* data = nullptr;                  ///< row-major from the minimum y
  std::size_t data_size = 0;
  bool occupancy = false;  ///< nav_msgs/OccupancyGrid values (int8 as bytes) instead of Costmap values
};

struct ReceivedUpdate {
  std::string frame_id;
  std::uint32_t x = 0, y = 0, size_x = 0, size_y = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

struct CostmapInboxOptions {
  std::string frame = "odom";
  int lethal_cost = 253;
  int lethal_occupancy = 99;
  Cell unknown = Cell::kUnknown;  ///< what NO_INFORMATION / -1 becomes
};

class CostmapInbox {
 public:
  /// `grid`: the controller's grid geometry (one layer). Every cell starts unknown.
  void reset(const GridGeometry& grid, const CostmapInboxOptions& options);

  bool accept(const ReceivedCostmap& m, std::string* why);
  bool accept(const ReceivedUpdate& u, std::string* why);

  /// Control thread: writes the cells that changed since the last call into
  /// `grid` (same geometry as reset()) through VoxelGrid::set(). Never
  /// allocates. Returns the number of cells changed.
  std::size_t apply(VoxelGrid& grid);

  std::uint64_t received() const { return received_.load(); }
  std::uint64_t refused() const { return refused_.load(); }
  std::uint64_t refused_size() const { return refused_size_.load(); }
  std::uint64_t refused_frame() const { return refused_frame_.load(); }
  std::uint64_t refused_geometry() const { return refused_geometry_.load(); }
  std::uint64_t accepted() const { return accepted_.load(); }

 private:
  bool refuse(std::atomic<std::uint64_t>* kind, std::string* why, const std::string& text);
  Cell cell_of(std::uint8_t v, bool occupancy) const;
  void write(int x0, int y0, std::uint32_t sx, std::uint32_t sy, const std::uint8_t* data, bool occupancy);

  GridGeometry geom_;
  CostmapInboxOptions options_;
  std::mutex mu_;
  std::vector<std::int8_t> staged_;  // the grid as received
  std::uint64_t version_ = 0, applied_version_ = 0;
  // the last full map: its offset in grid cells, size and value kind
  bool have_full_ = false;
  int full_x0_ = 0, full_y0_ = 0;
  std::uint32_t full_sx_ = 0, full_sy_ = 0;
  bool full_occupancy_ = false;
  std::atomic<std::uint64_t> received_{0}, refused_{0}, refused_size_{0}, refused_frame_{0}, refused_geometry_{0},
      accepted_{0};
};

}  // namespace maps
}  // namespace mppi
