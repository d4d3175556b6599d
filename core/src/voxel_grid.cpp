// VoxelGrid: indexing, change tracking and the "MPPIGRID 1" text format.
//
// File format (text, one grid per file):
//   line 1:  MPPIGRID 1 <nx> <ny> <nz> <rx> <ry> <rz> <ox> <oy> <oz>
//   then, for each layer iz = 0 .. nz-1:
//            layer <iz>
//            ny lines of exactly nx characters, row iy = 0 .. ny-1, column ix
//            ('.' free, '#' occupied, '?' unknown)
// Trailing blank lines are allowed, '\r' before '\n' is ignored. Anything
// else is an error naming file:line:column, the cause and a likely fix.
#include "mppi/voxel_grid.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "mppi/file_read.hpp"

namespace mppi {

namespace {
// Ranges kept before change tracking degrades to "all dirty" (keeps set()
// allocation free once reset() has reserved them).
constexpr std::size_t kMaxRanges = 4096;

char cell_char(std::int8_t v) {
  switch (v) {
    case 0: return '.';
    case 1: return '#';
    default: return '?';
  }
}
}  // namespace

bool GridGeometry::IsValid(std::string* error) const {
  static const char* axis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (size[i] <= 0) {
      if (error) *error = fmt::format("grid size along {} is {}; it must be a positive number of cells", axis[i], size[i]);
      return false;
    }
    if (!std::isfinite(resolution[i]) || !(resolution[i] > 0.0)) {
      if (error) *error = fmt::format("grid resolution along {} is {}; it must be a finite cell edge > 0 m", axis[i], resolution[i]);
      return false;
    }
    if (!std::isfinite(origin[i]) || std::fabs(origin[i]) > kMaxCoordinate) {
      if (error) *error = fmt::format("grid origin along {} is {}; it must be finite and within +-{:g} m", axis[i], origin[i], kMaxCoordinate);
      return false;
    }
    if (resolution[i] < kMinResolution || resolution[i] > kMaxCoordinate) {
      if (error) *error = fmt::format("grid resolution along {} is {} m; it must lie in [{:g}, {:g}] m", axis[i], resolution[i], kMinResolution, kMaxCoordinate);
      return false;
    }
  }
  const double cells = static_cast<double>(size[0]) * size[1] * size[2];
  if (cells > static_cast<double>(kMaxCells)) {
    if (error) *error = fmt::format("grid of {} x {} x {} cells is larger than the limit of {} cells; use a coarser resolution", size[0], size[1], size[2], kMaxCells);
    return false;
  }
  return true;
}

VoxelGrid::VoxelGrid(const GridGeometry& g, Cell fill) { reset(g, fill); }

void VoxelGrid::reset(const GridGeometry& g, Cell fill) {
  geom_ = g;
  std::size_t n = 1;
  for (int i = 0; i < 3; ++i) n *= static_cast<std::size_t>(std::max(0, g.size[i]));
  cells_.assign(n, static_cast<std::int8_t>(fill));
  changes_.clear();
  changes_.reserve(kMaxRanges);
  all_dirty_ = true;
  ++version_;
  update_cache();
}

void VoxelGrid::update_cache() {
  ox_ = static_cast<float>(geom_.origin[0]);
  oy_ = static_cast<float>(geom_.origin[1]);
  oz_ = static_cast<float>(geom_.origin[2]);
  for (int i = 0; i < 3; ++i) {
    const double r = geom_.resolution[i];
    inv_r_[i] = (r > 0.0 && std::isfinite(r)) ? static_cast<float>(1.0 / r) : 0.f;
  }
}

bool VoxelGrid::world_to_index(double x, double y, double z, int* ix, int* iy, int* iz) const {
  const double p[3] = {x, y, z};
  int idx[3];
  for (int i = 0; i < 3; ++i) {
    const double f = (p[i] - geom_.origin[i]) / geom_.resolution[i];
    if (!(f >= 0.0) || !(f < static_cast<double>(geom_.size[i]))) return false;  // NaN too
    idx[i] = std::min(static_cast<int>(std::floor(f)), geom_.size[i] - 1);
  }
  if (ix) *ix = idx[0];
  if (iy) *iy = idx[1];
  if (iz) *iz = idx[2];
  return true;
}

std::array<double, 3> VoxelGrid::center(int ix, int iy, int iz) const {
  return {geom_.origin[0] + (ix + 0.5) * geom_.resolution[0],
          geom_.origin[1] + (iy + 0.5) * geom_.resolution[1],
          geom_.origin[2] + (iz + 0.5) * geom_.resolution[2]};
}

bool VoxelGrid::contains_point(double x, double y, double z) const {
  return world_to_index(x, y, z, nullptr, nullptr, nullptr);
}

void VoxelGrid::record_change(std::size_t first, std::size_t last) {
  ++version_;
  if (all_dirty_) return;
  if (!changes_.empty()) {
    Range& r = changes_.back();
    if (first <= r.last + 1 && last + 1 >= r.first) {  // touches or overlaps the last range
      r.first = std::min(r.first, first);
      r.last = std::max(r.last, last);
      return;
    }
  }
  if (changes_.size() >= kMaxRanges) {  // too fragmented: upload everything
    all_dirty_ = true;
    changes_.clear();
    return;
  }
  changes_.push_back({first, last});
}

void VoxelGrid::set(int ix, int iy, int iz, Cell c) {
  if (!contains_index(ix, iy, iz)) return;
  const std::size_t i = index(ix, iy, iz);
  const auto v = static_cast<std::int8_t>(c);
  if (cells_[i] == v) return;
  cells_[i] = v;
  record_change(i, i);
}

void VoxelGrid::copy_from(const VoxelGrid& src) {
  if (&src == this) return;
  if (!(src.geom_ == geom_) || src.cells_.size() != cells_.size()) {
    // Different geometry: take the source's geometry and treat it all as new.
    geom_ = src.geom_;
    cells_ = src.cells_;
    update_cache();
    mark_all_dirty();
    return;
  }
  const std::size_t n = cells_.size();
  const std::int8_t* s = src.cells_.data();
  std::int8_t* d = cells_.data();
  std::size_t i = 0;
  while (i < n) {
    if (s[i] == d[i]) { ++i; continue; }
    const std::size_t first = i;
    while (i < n && s[i] != d[i]) { d[i] = s[i]; ++i; }
    record_change(first, i - 1);
  }
}

std::size_t VoxelGrid::count(Cell c) const {
  const auto v = static_cast<std::int8_t>(c);
  return static_cast<std::size_t>(std::count(cells_.begin(), cells_.end(), v));
}

// ---- persistence -----------------------------------------------------------

bool VoxelGrid::save(const std::string& path, std::string* error) const {
  std::string why;
  if (!geom_.IsValid(&why)) {
    if (error) *error = fmt::format("{}: cannot save grid: {}", path, why);
    return false;
  }
  std::string text = fmt::format("MPPIGRID 1 {} {} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n",
                                 geom_.size[0], geom_.size[1], geom_.size[2], geom_.resolution[0],
                                 geom_.resolution[1], geom_.resolution[2], geom_.origin[0],
                                 geom_.origin[1], geom_.origin[2]);
  const int nx = geom_.size[0], ny = geom_.size[1], nz = geom_.size[2];
  text.reserve(text.size() + cells_.size() + static_cast<std::size_t>(ny + 1) * nz * 12);
  for (int iz = 0; iz < nz; ++iz) {
    text += fmt::format("layer {}\n", iz);
    for (int iy = 0; iy < ny; ++iy) {
      const std::int8_t* row = cells_.data() + index(0, iy, iz);
      for (int ix = 0; ix < nx; ++ix) text.push_back(cell_char(row[ix]));
      text.push_back('\n');
    }
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) {
      if (error) *error = fmt::format("{}: cannot open for writing: {}; check that the directory exists and is writable", tmp, std::strerror(errno));
      return false;
    }
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    f.flush();
    if (!f) {
      if (error) *error = fmt::format("{}: write failed (disk full?)", tmp);
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    if (error) *error = fmt::format("{}: cannot rename {} to it: {}", path, tmp, std::strerror(errno));
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

namespace {

struct LineReader {
  const std::string& text;
  std::size_t pos = 0;
  int line = 0;
  // Next line without '\n' (and a trailing '\r'); false at end of text.
  bool next(std::string_view* out) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::size_t len = end - pos;
    if (len > 0 && text[pos + len - 1] == '\r') --len;
    *out = std::string_view(text.data() + pos, len);
    pos = end + 1;
    ++line;
    return true;
  }
};

std::string printable(std::string_view s, std::size_t max = 24) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < max; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 32 && c < 127) out.push_back(static_cast<char>(c));
    else out += fmt::format("\\x{:02x}", c);
  }
  if (s.size() > max) out += "...";
  return out;
}

struct Token { std::string_view text; int col; };

std::vector<Token> split(std::string_view s) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    const std::size_t b = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    out.push_back({s.substr(b, i - b), static_cast<int>(b) + 1});
    if (out.size() > 64) break;
  }
  return out;
}

bool parse_int(std::string_view s, long long* v) {
  if (s.empty() || s.size() > 18) return false;
  std::string tmp(s);
  char* end = nullptr;
  errno = 0;
  const long long r = std::strtoll(tmp.c_str(), &end, 10);
  if (errno != 0 || end != tmp.c_str() + tmp.size()) return false;
  *v = r;
  return true;
}

bool parse_double(std::string_view s, double* v) {
  if (s.empty() || s.size() > 64) return false;
  std::string tmp(s);
  char* end = nullptr;
  errno = 0;
  const double r = std::strtod(tmp.c_str(), &end);
  if (end != tmp.c_str() + tmp.size() || errno == ERANGE) return false;
  *v = r;
  return true;
}

}  // namespace

bool VoxelGrid::parse(const std::string& text, const std::string& name, VoxelGrid* out,
                      std::string* error) {
  auto fail = [&](int line, int col, const std::string& why) {
    if (error) *error = fmt::format("{}:{}:{}: {}", name, line, col, why);
    return false;
  };
  static const char* kHeader = "expected header 'MPPIGRID 1 nx ny nz rx ry rz ox oy oz'";
  LineReader in{text};
  std::string_view line;
  if (!in.next(&line)) return fail(1, 1, fmt::format("empty file; {}", kHeader));
  const std::vector<Token> tok = split(line);
  if (tok.empty() || tok[0].text != "MPPIGRID")
    return fail(1, 1, fmt::format("not an MPPI grid file (starts with '{}'); {}", printable(line), kHeader));
  if (tok.size() < 2 || tok[1].text != "1")
    return fail(1, tok.size() < 2 ? static_cast<int>(line.size()) + 1 : tok[1].col,
                "unsupported format version (this reader knows version 1)");
  if (tok.size() != 11)
    return fail(1, tok.size() > 11 ? tok[11].col : static_cast<int>(line.size()) + 1,
                fmt::format("header has {} fields, expected 11; {}", tok.size(), kHeader));
  GridGeometry g;
  static const char* kField[9] = {"nx", "ny", "nz", "rx", "ry", "rz", "ox", "oy", "oz"};
  for (int i = 0; i < 3; ++i) {
    long long v = 0;
    const Token& t = tok[2 + i];
    if (!parse_int(t.text, &v))
      return fail(1, t.col, fmt::format("{} '{}' is not an integer", kField[i], printable(t.text)));
    if (v <= 0 || v > 1000000)
      return fail(1, t.col, fmt::format("{} = {} is out of range [1, 1000000]", kField[i], v));
    g.size[i] = static_cast<int>(v);
  }
  for (int i = 0; i < 6; ++i) {
    double v = 0;
    const Token& t = tok[5 + i];
    if (!parse_double(t.text, &v) || !std::isfinite(v))
      return fail(1, t.col, fmt::format("{} '{}' is not a finite number", kField[3 + i], printable(t.text)));
    if (i < 3) {
      if (!(v > 0.0))
        return fail(1, t.col, fmt::format("resolution {} = {} must be > 0 (cell edge in metres)", kField[3 + i], v));
      g.resolution[i] = v;
    } else {
      g.origin[i - 3] = v;
    }
  }
  std::string why;
  if (!g.IsValid(&why)) return fail(1, 1, why);
  const std::size_t nx = g.size[0], ny = g.size[1], nz = g.size[2];
  // The file must at least hold every row before we allocate the grid.
  const std::size_t need = nz * ny * (nx + 1);
  if (text.size() - std::min(text.size(), in.pos) < need)
    return fail(in.line + 1, 1, fmt::format("file is too short for {} x {} x {} cells ({} bytes of rows needed, {} present); the header does not match the data", nx, ny, nz, need, text.size() - std::min(text.size(), in.pos)));

  VoxelGrid grid;
  grid.reset(g, Cell::kUnknown);
  std::int8_t* cells = grid.cells_.data();
  for (std::size_t iz = 0; iz < nz; ++iz) {
    if (!in.next(&line))
      return fail(in.line + 1, 1, fmt::format("missing 'layer {}' (the header declares {} layers)", iz, nz));
    const std::vector<Token> lt = split(line);
    long long li = -1;
    if (lt.size() != 2 || lt[0].text != "layer" || !parse_int(lt[1].text, &li) ||
        li != static_cast<long long>(iz))
      return fail(in.line, 1, fmt::format("expected 'layer {}', got '{}'; rows are {} lines of {} characters per layer", iz, printable(line), ny, nx));
    for (std::size_t iy = 0; iy < ny; ++iy) {
      if (!in.next(&line))
        return fail(in.line + 1, 1, fmt::format("missing row {} of layer {} (the header declares {} rows)", iy, iz, ny));
      std::int8_t* row = cells + (iz * ny + iy) * nx;
      for (std::size_t ix = 0; ix < nx && ix < line.size(); ++ix) {
        switch (line[ix]) {
          case '.': row[ix] = 0; break;
          case '#': row[ix] = 1; break;
          case '?': row[ix] = -1; break;
          default:
            return fail(in.line, static_cast<int>(ix) + 1,
                        fmt::format("invalid cell '{}' (use '.' free, '#' occupied, '?' unknown)", printable(line.substr(ix, 1))));
        }
      }
      if (line.size() != nx) {
        const bool is_layer = line.substr(0, 5) == "layer";
        return fail(in.line, static_cast<int>(std::min(line.size(), nx)) + 1,
                    fmt::format("row {} of layer {} has {} cells, the header declares nx = {}{}", iy, iz, line.size(), nx,
                                is_layer ? " (too few rows in the previous layer?)" : ""));
      }
    }
  }
  while (in.next(&line)) {
    if (line.find_first_not_of(" \t") != std::string_view::npos)
      return fail(in.line, 1, fmt::format("unexpected data after the last layer ('{}'); the header declares {} layers", printable(line), nz));
  }
  grid.outside_ = out->outside_;
  grid.version_ = out->version_ + 1;
  *out = std::move(grid);
  out->changes_.reserve(kMaxRanges);
  out->all_dirty_ = true;
  return true;
}

bool VoxelGrid::load(const std::string& path, VoxelGrid* out, std::string* error) {
  // A regular file only (a FIFO or /dev/zero is refused at once), and no
  // larger than the largest grid's text: at most two bytes a cell (a cell and
  // a line break) plus the header and layer lines.
  const std::size_t limit = 3 * GridGeometry::kMaxCells;
  std::string text, why;
  if (!read_regular_file(path, limit, "grid file", &text, &why)) {
    if (error) *error = why;
    return false;
  }
  return parse(text, path, out, error);
}

}  // namespace mppi
