// mppi/voxel_grid.hpp - the 3D occupancy grid shared by map sources and costs.
//
// Cells: free 0, occupied 1, unknown -1 (the paper's labels). Resolution is
// per axis (the paper: 1 m in x and y, 0.2 m layers in z). Storage is layer
// by layer along z: index = (iz * ny + iy) * nx + ix. Lookups outside the grid
// return the configured out-of-map value. Writers record what they changed so
// that a GPU copy can be refreshed incrementally.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace mppi {

enum class Cell : std::int8_t { kUnknown = -1, kFree = 0, kOccupied = 1 };

struct GridGeometry {
  /// Largest grid accepted by IsValid() (and thus by load()).
  static constexpr std::size_t kMaxCells = std::size_t{1} << 28;
  /// Bounds on |origin| and resolution accepted by IsValid() [m] (keeps
  /// index <-> world conversions exact to well below a cell).
  static constexpr double kMaxCoordinate = 1e7;
  static constexpr double kMinResolution = 1e-6;
  std::array<int, 3> size{0, 0, 0};              ///< cells along x, y, z
  std::array<double, 3> resolution{1, 1, 1};     ///< cell edge per axis [m]
  std::array<double, 3> origin{0, 0, 0};         ///< world position of the min corner [m]
  /// Checks sizes > 0, resolutions in [kMinResolution, kMaxCoordinate], |origin| <=
  /// kMaxCoordinate, at most kMaxCells cells; one-line reason on failure.
  bool IsValid(std::string* error) const;
  bool operator==(const GridGeometry& o) const {
    return size == o.size && resolution == o.resolution && origin == o.origin;
  }
};

class VoxelGrid {
 public:
  VoxelGrid() = default;
  VoxelGrid(const GridGeometry& g, Cell fill);
  void reset(const GridGeometry& g, Cell fill);

  const GridGeometry& geometry() const { return geom_; }
  int nx() const { return geom_.size[0]; }
  int ny() const { return geom_.size[1]; }
  int nz() const { return geom_.size[2]; }
  std::size_t cell_count() const { return cells_.size(); }

  /// Value returned for points outside the grid.
  Cell outside() const { return outside_; }
  void set_outside(Cell c) { outside_ = c; }

  std::size_t index(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * geom_.size[1] + iy) * geom_.size[0] + ix;
  }
  bool contains_index(int ix, int iy, int iz) const {
    return ix >= 0 && iy >= 0 && iz >= 0 && ix < geom_.size[0] && iy < geom_.size[1] &&
           iz < geom_.size[2];
  }
  /// World point -> cell indices (floor). Returns false if outside.
  bool world_to_index(double x, double y, double z, int* ix, int* iy, int* iz) const;
  /// Cell centre in world coordinates.
  std::array<double, 3> center(int ix, int iy, int iz) const;
  bool contains_point(double x, double y, double z) const;

  Cell at(int ix, int iy, int iz) const {
    return contains_index(ix, iy, iz) ? static_cast<Cell>(cells_[index(ix, iy, iz)]) : outside_;
  }
  /// Hot path lookup of a world point.
  Cell at_point(float x, float y, float z) const {
    const float fx = (x - ox_) * inv_r_[0], fy = (y - oy_) * inv_r_[1], fz = (z - oz_) * inv_r_[2];
    // Bounds in float first: converting a huge or infinite value to int is undefined.
    if (!(fx >= 0.f && fy >= 0.f && fz >= 0.f && fx < static_cast<float>(geom_.size[0]) &&
          fy < static_cast<float>(geom_.size[1]) && fz < static_cast<float>(geom_.size[2])))
      return outside_;
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
    if (ix >= geom_.size[0] || iy >= geom_.size[1] || iz >= geom_.size[2]) return outside_;
    return static_cast<Cell>(cells_[index(ix, iy, iz)]);
  }

  /// Writes one cell; records the change if the value differs. Indices
  /// outside the grid are ignored. Never allocates: past 4096 separate
  /// ranges the grid becomes all_dirty() instead.
  void set(int ix, int iy, int iz, Cell c);
  /// Copies every cell of `src` into this grid. Same geometry: in place,
  /// recording only the runs that differ (no allocation). Other geometry:
  /// takes src's geometry and cells and marks everything dirty.
  void copy_from(const VoxelGrid& src);

  const std::int8_t* data() const { return cells_.data(); }
  std::int8_t* mutable_data() { mark_all_dirty(); return cells_.data(); }

  // ---- change tracking (for incremental GPU upload) ----
  /// Monotonic counter bumped by every change.
  std::uint64_t version() const { return version_; }
  /// Linear index ranges [first, last] changed since clear_changes(); if
  /// all_dirty() the whole grid must be treated as changed.
  struct Range { std::size_t first, last; };
  const std::vector<Range>& changes() const { return changes_; }
  bool all_dirty() const { return all_dirty_; }
  void clear_changes() { changes_.clear(); all_dirty_ = false; }
  void mark_all_dirty() { all_dirty_ = true; changes_.clear(); ++version_; }

  std::size_t count(Cell c) const;

  // ---- persistence ----
  /// Native text format "MPPIGRID 1": a header line
  ///   "MPPIGRID 1 nx ny nz rx ry rz ox oy oz"
  /// then for each layer iz a line "layer <iz>" followed by ny rows (iy
  /// ascending) of nx characters: '.' free, '#' occupied, '?' unknown.
  /// save() writes atomically (temporary file + rename). load() validates
  /// everything; errors are one line "file:line:col: cause; fix". On failure
  /// *out is left unchanged. The outside value of *out is kept.
  bool save(const std::string& path, std::string* error) const;
  static bool load(const std::string& path, VoxelGrid* out, std::string* error);
  /// load() on text already in memory; `name` is used in error messages.
  static bool parse(const std::string& text, const std::string& name, VoxelGrid* out,
                    std::string* error);

 private:
  void update_cache();
  void record_change(std::size_t first, std::size_t last);
  GridGeometry geom_;
  std::vector<std::int8_t> cells_;
  Cell outside_ = Cell::kFree;
  float ox_ = 0, oy_ = 0, oz_ = 0;
  float inv_r_[3] = {1, 1, 1};
  std::uint64_t version_ = 0;
  std::vector<Range> changes_;
  bool all_dirty_ = true;
};

}  // namespace mppi
