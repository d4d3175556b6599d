// grid_file: a world (or map) read from a file - the native MPPIGRID text
// format (VoxelGrid::save) or an OctoMap binary tree (.bt).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "basic.hpp"

#include "mppi/file_read.hpp"
#include "octomap_stream.hpp"

#ifdef MPPI_MAPS_WITH_OCTOMAP
#include <octomap/OcTree.h>

#include <sstream>
#endif

namespace mppi {
namespace maps {

// ---- OccupiedCellsGeometry ---------------------------------------------------

OccupiedCellsGeometry::OccupiedCellsGeometry(const VoxelGrid& grid, double ground) : ground_(ground) {
  const GridGeometry& g = grid.geometry();
  size_ = g.resolution;
  for (int i = 0; i < 3; ++i) {
    bounds_[i] = g.origin[i];
    bounds_[3 + i] = g.origin[i] + g.size[i] * g.resolution[i];
  }
  for (int iz = 0; iz < grid.nz(); ++iz)
    for (int iy = 0; iy < grid.ny(); ++iy)
      for (int ix = 0; ix < grid.nx(); ++ix)
        if (grid.at(ix, iy, iz) == Cell::kOccupied) {
          boxes_.push_back({static_cast<float>(g.origin[0] + ix * size_[0]),
                            static_cast<float>(g.origin[1] + iy * size_[1]),
                            static_cast<float>(g.origin[2] + iz * size_[2])});
        }
}

double OccupiedCellsGeometry::distance(const double* p) const {
  double best2 = std::numeric_limits<double>::infinity();
  double inside = -std::numeric_limits<double>::infinity();  // largest negative depth
  bool is_inside = false;
  for (const auto& b : boxes_) {
    double out2 = 0.0, depth = std::numeric_limits<double>::infinity();
    bool in = true;
    for (int i = 0; i < 3; ++i) {
      const double lo = b[i], hi = b[i] + size_[i];
      const double d = std::max(lo - p[i], p[i] - hi);
      if (d > 0) { out2 += d * d; in = false; }
      depth = std::min(depth, -d);
    }
    if (in) { is_inside = true; inside = std::max(inside, -depth); }
    else best2 = std::min(best2, out2);
  }
  const double d = is_inside ? inside : std::sqrt(best2);
  return std::min(d, p[2] - ground_);
}

std::vector<std::string> OccupiedCellsGeometry::primitives() const {
  std::vector<std::string> out;
  out.reserve(boxes_.size() + 1);
  for (const auto& b : boxes_)
    out.push_back(fmt::format("box {:g} {:g} {:g} {:g} {:g} {:g}", b[0], b[1], b[2], b[0] + size_[0],
                              b[1] + size_[1], b[2] + size_[2]));
  out.push_back(fmt::format("ground {:g}", ground_));
  return out;
}

// ---- grid_file ---------------------------------------------------------------

void GridFileSource::on_declare_parameters(ParameterDeclarer& p) {
  p.add("path", &path_, std::string()).required()
      .describe("grid file: an MPPIGRID text file (VoxelGrid::save) or an OctoMap .bt file; relative paths are "
                "resolved against the YAML file's directory");
  p.add("format", &format_, std::string("auto")).choices({"auto", "mppigrid", "octomap"})
      .describe("file format; auto: octomap for .bt, else mppigrid");
  p.add("resolution", &resolution_, std::vector<double>{}).size_range(0, 3).positive().unit("m")
      .describe("cell edge along x, y, z; empty = the file's. mppigrid: must match the file; octomap: the "
                "grid the tree is sampled into");
  p.add("size", &size_, std::vector<int>{}).size_range(0, 3).at_least(1)
      .describe("expected cells along x, y, z; empty = whatever the file holds; a mismatch is an error");
  p.add("unobserved", &unobserved_, std::string("unknown")).choices({"unknown", "free"})
      .describe("octomap: value of cells the tree has no observation for");
  p.add("ground_height", &ground_height_, 0.0).unit("m")
      .describe("height of the ground plane in the exact geometry (distance, collisions)");
  p.add("outside", &outside_, std::string("free")).choices({"free", "unknown", "occupied"})
      .describe(kOutsideDescription);
}

bool GridFileSource::on_validate(std::string* error) const {
  if (path_.empty()) {
    *error = "path is empty; give the grid file to load";
    return false;
  }
  if (!resolution_.empty() && resolution_.size() != 3) {
    *error = fmt::format("resolution needs 3 values [rx, ry, rz] (or none), got {}", resolution_.size());
    return false;
  }
  for (std::size_t i = 0; i < resolution_.size(); ++i)
    if (!(resolution_[i] > 0.0) || !std::isfinite(resolution_[i])) {
      *error = fmt::format("resolution[{}] = {} must be > 0", i, resolution_[i]);
      return false;
    }
  if (!size_.empty() && size_.size() != 3) {
    *error = fmt::format("size needs 3 values [nx, ny, nz] (or none), got {}", size_.size());
    return false;
  }
  return true;
}

bool GridFileSource::load_octomap(const std::string& path, const std::vector<double>& resolution,
                                  Cell unobserved, VoxelGrid* out, std::string* error) {
#ifndef MPPI_MAPS_WITH_OCTOMAP
  (void)resolution; (void)unobserved; (void)out;
  if (error) *error = fmt::format("{}: OctoMap support was not built (install liboctomap-dev and reconfigure)", path);
  return false;
#else
  // The file is data from anywhere: read it whole within a limit, check the
  // node stream iteratively (depth, size, truncation), and give liboctomap
  // only the checked canonical stream.
  std::string bytes;
  if (!read_regular_file(path, kMaxOctomapFileBytes, "OctoMap file", &bytes, error)) return false;
  OctomapStream checked;
  if (!check_octomap_binary(bytes, path, &checked, error)) return false;
  bytes.clear();
  bytes.shrink_to_fit();
  octomap::OcTree tree(0.1);
  {
    std::istringstream in(checked.canonical);
    if (!tree.readBinary(in)) {
      if (error) *error = fmt::format("{}: not a readable OctoMap binary tree (.bt); write it with OcTree::writeBinary()", path);
      return false;
    }
  }
  if (tree.size() == 0) {
    if (error) *error = fmt::format("{}: the OctoMap tree is empty", path);
    return false;
  }
  double mn[3], mx[3];
  tree.getMetricMin(mn[0], mn[1], mn[2]);
  tree.getMetricMax(mx[0], mx[1], mx[2]);
  GridGeometry g;
  for (int i = 0; i < 3; ++i) {
    g.resolution[i] = resolution.empty() ? tree.getResolution() : resolution[i];
    g.origin[i] = mn[i];
    const double cells = std::max(1.0, std::ceil((mx[i] - mn[i]) / g.resolution[i] - 1e-9));
    if (!(cells <= static_cast<double>(GridGeometry::kMaxCells))) {
      if (error) *error = fmt::format("{}: the tree spans {:g} m along axis {}, {:g} cells at {:g} m: more than the "
                                      "limit of {} cells; use a coarser resolution", path, mx[i] - mn[i], i, cells,
                                      g.resolution[i], GridGeometry::kMaxCells);
      return false;
    }
    g.size[i] = static_cast<int>(cells);
  }
  std::string why;
  if (!g.IsValid(&why)) {
    if (error) *error = fmt::format("{}: {}", path, why);
    return false;
  }
  VoxelGrid grid(g, unobserved);
  auto range = [&](int i, double lo, double hi, int* a, int* b) {
    *a = std::max(0, static_cast<int>(std::floor((lo - g.origin[i]) / g.resolution[i] + 1e-9)));
    *b = std::min(g.size[i] - 1, static_cast<int>(std::ceil((hi - g.origin[i]) / g.resolution[i] - 1e-9)) - 1);
    return *a <= *b;
  };
  // Free leaves: cells whose centre they hold. Occupied leaves: every cell
  // they overlap (second pass, so obstacles are never lost to coarse cells).
  for (int pass = 0; pass < 2; ++pass) {
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      const bool occ = tree.isNodeOccupied(*it);
      if (occ != (pass == 1)) continue;
      const double h = 0.5 * it.getSize();
      const double c[3] = {it.getX(), it.getY(), it.getZ()};
      int lo[3], hi[3];
      bool any = true;
      for (int i = 0; i < 3; ++i) {
        if (occ) {
          any = any && range(i, c[i] - h, c[i] + h, &lo[i], &hi[i]);
        } else {  // centres inside [c - h, c + h)
          lo[i] = std::max(0, static_cast<int>(std::ceil((c[i] - h - g.origin[i]) / g.resolution[i] - 0.5 - 1e-9)));
          hi[i] = std::min(g.size[i] - 1, static_cast<int>(std::ceil((c[i] + h - g.origin[i]) / g.resolution[i] - 0.5 - 1e-9)) - 1);
          any = any && lo[i] <= hi[i];
        }
      }
      if (!any) continue;
      for (int iz = lo[2]; iz <= hi[2]; ++iz)
        for (int iy = lo[1]; iy <= hi[1]; ++iy)
          for (int ix = lo[0]; ix <= hi[0]; ++ix) grid.set(ix, iy, iz, occ ? Cell::kOccupied : Cell::kFree);
    }
  }
  grid.set_outside(out->outside());
  *out = std::move(grid);
  out->mark_all_dirty();
  return true;
#endif
}

void GridFileSource::on_init(const InitContext& ctx) {
  std::filesystem::path p(path_);
  if (p.is_relative() && !ctx.config_dir.empty()) p = std::filesystem::path(ctx.config_dir) / p;
  const std::string path = p.string();
  std::string fmt_name = format_;
  if (fmt_name == "auto") fmt_name = p.extension() == ".bt" ? "octomap" : "mppigrid";
  std::string err;
  VoxelGrid loaded;
  if (fmt_name == "octomap") {
    if (!load_octomap(path, resolution_, unobserved_ == "free" ? Cell::kFree : Cell::kUnknown, &loaded, &err))
      throw PluginError(err);
  } else {
    if (!VoxelGrid::load(path, &loaded, &err)) throw PluginError(err);
    if (!resolution_.empty()) {
      const auto& r = loaded.geometry().resolution;
      for (int i = 0; i < 3; ++i)
        if (std::fabs(r[i] - resolution_[i]) > 1e-9 * std::max(1.0, resolution_[i]))
          throw PluginError(fmt::format("{}: resolution {:g} x {:g} x {:g} m does not match the declared resolution "
                                        "{:g} x {:g} x {:g} m; fix `resolution` or regenerate the file",
                                        path, r[0], r[1], r[2], resolution_[0], resolution_[1], resolution_[2]));
    }
  }
  if (!size_.empty()) {
    const auto& s = loaded.geometry().size;
    if (s[0] != size_[0] || s[1] != size_[1] || s[2] != size_[2])
      throw PluginError(fmt::format("{}: grid of {} x {} x {} cells does not match the declared size {} x {} x {}; "
                                    "fix `size` or use another file",
                                    path, s[0], s[1], s[2], size_[0], size_[1], size_[2]));
  }
  loaded.set_outside(parse_outside(outside_));
  grid_ = std::move(loaded);
  geometry_ = std::make_unique<OccupiedCellsGeometry>(grid_, ground_height_);
  if (logger())
    logger()->info(fmt::format("{}: loaded {} ({} x {} x {} cells, {}), {} occupied", ctx.instance, path,
                               grid_.nx(), grid_.ny(), grid_.nz(), extent_text(grid_.geometry()),
                               grid_.count(Cell::kOccupied)));
}

void GridFileSource::initialize(VoxelGrid& grid) {
  grid.reset(grid_.geometry(), Cell::kUnknown);
  grid.copy_from(grid_);
  grid.set_outside(grid_.outside());
}

}  // namespace maps
}  // namespace mppi
