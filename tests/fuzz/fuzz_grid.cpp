// libFuzzer target: VoxelGrid::parse (the MPPIGRID 1 reader behind
// VoxelGrid::load) on arbitrary bytes. It must never crash, hang or allocate
// more than the input justifies; on success the grid must be consistent.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "mppi/voxel_grid.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mppi::VoxelGrid grid;
  std::string error;
  if (!mppi::VoxelGrid::parse(text, "fuzz.mppigrid", &grid, &error)) {
    if (error.empty() || error.find('\n') != std::string::npos) std::abort();  // one-line error required
    if (error.rfind("fuzz.mppigrid:", 0) != 0) std::abort();                    // names the file
    return 0;
  }
  std::string why;
  if (!grid.geometry().IsValid(&why)) std::abort();
  const auto& s = grid.geometry().size;
  if (grid.cell_count() != static_cast<std::size_t>(s[0]) * s[1] * s[2]) std::abort();
  if (grid.cell_count() > size) std::abort();  // every cell came from a byte of input
  for (std::size_t i = 0; i < grid.cell_count(); ++i) {
    const int v = grid.data()[i];
    if (v < -1 || v > 1) std::abort();
  }
  const auto c = grid.center(s[0] - 1, s[1] - 1, s[2] - 1);
  int ix, iy, iz;
  if (grid.world_to_index(c[0], c[1], c[2], &ix, &iy, &iz) &&
      (ix != s[0] - 1 || iy != s[1] - 1 || iz != s[2] - 1))
    std::abort();
  return 0;
}
