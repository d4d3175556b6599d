// map_io.cpp - map_server YAML + PGM/PNG loading, Nav2 static layer conversion.
#include "mppi/costmap2d/map_io.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#if defined(MPPI_COSTMAP2D_HAS_PNG)
#include <png.h>
#endif

namespace mppi {
namespace costmap2d {
namespace {

std::string at_mark(const std::string& name, const YAML::Mark& m) {
  std::ostringstream os;
  os << name << ":" << (m.line >= 0 ? m.line + 1 : 1) << ":" << (m.column >= 0 ? m.column + 1 : 1);
  return os.str();
}

bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}

std::string dirname_of(const std::string& path) {
  const std::size_t s = path.find_last_of('/');
  if (s == std::string::npos) return "";
  return path.substr(0, s + 1);
}

bool read_file(const std::string& path, std::string* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}

bool scalar_double(const YAML::Node& n, const std::string& name, const std::string& key, double* out,
                   std::string* error) {
  if (!n.IsScalar())
    return fail(error, at_mark(name, n.Mark()) + ": '" + key + "' must be a number");
  try {
    *out = n.as<double>();
  } catch (const YAML::Exception&) {
    return fail(error, at_mark(name, n.Mark()) + ": '" + key + "' is '" + n.Scalar() +
                           "', not a number; write a decimal number");
  }
  if (!std::isfinite(*out))
    return fail(error, at_mark(name, n.Mark()) + ": '" + key + "' must be finite");
  return true;
}

}  // namespace

bool png_supported() {
#if defined(MPPI_COSTMAP2D_HAS_PNG)
  return true;
#else
  return false;
#endif
}

bool parse_map_yaml(const std::string& text, const std::string& name, MapMetadata* out,
                    std::string* error) {
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return fail(error, at_mark(name, e.mark) + ": YAML syntax error: " + e.msg +
                           "; fix the map YAML's syntax");
  }
  if (!doc.IsMap())
    return fail(error, at_mark(name, doc.Mark()) +
                           ": a map YAML is a mapping (image, resolution, origin, negate, "
                           "occupied_thresh, free_thresh, mode)");
  // yaml-cpp keeps duplicate keys silently (the first wins): reject them.
  std::set<std::string> seen;
  for (const auto& kv : doc) {
    const std::string k = kv.first.Scalar();
    if (!seen.insert(k).second)
      return fail(error, at_mark(name, kv.first.Mark()) + ": duplicate key '" + k +
                             "'; keep one");
  }
  MapMetadata m;
  auto missing = [&](const char* key, const char* hint) {
    return fail(error, at_mark(name, doc.Mark()) + ": missing key '" + key + "'; add " + hint);
  };
  // image
  const YAML::Node image = doc["image"];
  if (!image) return missing("image", "'image: <file>.pgm' (relative to the YAML's folder)");
  if (!image.IsScalar() || image.Scalar().empty())
    return fail(error, at_mark(name, image.Mark()) + ": 'image' must be a file name");
  m.image = image.Scalar();
  m.image_path = (!m.image.empty() && m.image[0] == '/') ? m.image : dirname_of(name) + m.image;
  // resolution
  const YAML::Node res = doc["resolution"];
  if (!res) return missing("resolution", "'resolution: <m per pixel>'");
  if (!scalar_double(res, name, "resolution", &m.resolution, error)) return false;
  if (!(m.resolution >= CostmapGeometry::kMinResolution && m.resolution <= CostmapGeometry::kMaxCoordinate))
    return fail(error, at_mark(name, res.Mark()) + ": 'resolution' " + res.Scalar() +
                           " must be > 0 (metres per pixel, e.g. 0.05)");
  // origin
  const YAML::Node origin = doc["origin"];
  if (!origin) return missing("origin", "'origin: [x, y, yaw]'");
  if (!origin.IsSequence() || origin.size() != 3)
    return fail(error, at_mark(name, origin.Mark()) +
                           ": 'origin' must be a list of 3 numbers [x, y, yaw]");
  for (std::size_t i = 0; i < 3; ++i)
    if (!scalar_double(origin[i], name, "origin", &m.origin[i], error)) return false;
  if (std::fabs(m.origin[0]) > CostmapGeometry::kMaxCoordinate ||
      std::fabs(m.origin[1]) > CostmapGeometry::kMaxCoordinate)
    return fail(error, at_mark(name, origin.Mark()) + ": 'origin' x and y must be within +-1e7 m");
  // negate
  const YAML::Node neg = doc["negate"];
  if (neg) {
    const std::string s = neg.IsScalar() ? neg.Scalar() : std::string();
    if (s == "0" || s == "false" || s == "False") m.negate = false;
    else if (s == "1" || s == "true" || s == "True") m.negate = true;
    else
      return fail(error, at_mark(name, neg.Mark()) + ": 'negate' is '" + s + "'; use 0 or 1");
  }
  // thresholds
  const YAML::Node occ = doc["occupied_thresh"], fr = doc["free_thresh"];
  if (!occ) return missing("occupied_thresh", "'occupied_thresh: 0.65'");
  if (!fr) return missing("free_thresh", "'free_thresh: 0.196'");
  if (!scalar_double(occ, name, "occupied_thresh", &m.occupied_thresh, error)) return false;
  if (!scalar_double(fr, name, "free_thresh", &m.free_thresh, error)) return false;
  if (m.occupied_thresh < 0.0 || m.occupied_thresh > 1.0)
    return fail(error, at_mark(name, occ.Mark()) + ": 'occupied_thresh' " + occ.Scalar() +
                           " is outside [0, 1]; it is a probability (e.g. 0.65)");
  if (m.free_thresh < 0.0 || m.free_thresh > 1.0)
    return fail(error, at_mark(name, fr.Mark()) + ": 'free_thresh' " + fr.Scalar() +
                           " is outside [0, 1]; it is a probability (e.g. 0.196)");
  if (m.free_thresh > m.occupied_thresh)
    return fail(error, at_mark(name, fr.Mark()) + ": 'free_thresh' " + fr.Scalar() +
                           " exceeds 'occupied_thresh' " + occ.Scalar() +
                           "; free_thresh must be <= occupied_thresh");
  // mode
  const YAML::Node mode = doc["mode"];
  if (mode) {
    const std::string s = mode.IsScalar() ? mode.Scalar() : std::string();
    if (s == "trinary") m.mode = MapMode::kTrinary;
    else if (s == "scale") m.mode = MapMode::kScale;
    else if (s == "raw") m.mode = MapMode::kRaw;
    else
      return fail(error, at_mark(name, mode.Mark()) + ": 'mode' is '" + s +
                             "'; use trinary, scale or raw");
  }
  *out = m;
  return true;
}

bool load_map_yaml(const std::string& path, MapMetadata* out, std::string* error) {
  std::string text;
  if (!read_file(path, &text))
    return fail(error, path + ": cannot read the map YAML; check the path");
  return parse_map_yaml(text, path, out, error);
}

bool parse_pgm(const std::string& b, const std::string& name, Image* out, std::string* error) {
  std::size_t pos = 0;
  // Line and column of a byte offset (1-based), for messages.
  auto where = [&](std::size_t p) {
    int line = 1, col = 1;
    for (std::size_t i = 0; i < p && i < b.size(); ++i) {
      if (b[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return name + ":" + std::to_string(line) + ":" + std::to_string(col);
  };
  auto skip_ws = [&]() {
    while (pos < b.size()) {
      if (b[pos] == '#') {
        while (pos < b.size() && b[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(b[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
  };
  auto read_uint = [&](const char* what, long* v) {
    skip_ws();
    const std::size_t start = pos;
    long x = 0;
    while (pos < b.size() && std::isdigit(static_cast<unsigned char>(b[pos])) && x < 100000000)
      x = x * 10 + (b[pos++] - '0');
    if (pos == start)
      return fail(error, where(start) + ": PGM header: expected the " + std::string(what) +
                             " (a positive integer); the file is not a valid PGM");
    *v = x;
    return true;
  };
  if (b.size() < 2 || b[0] != 'P')
    return fail(error, name + ": not a PGM image (no 'P2'/'P5' magic); convert it to an 8-bit PGM");
  const char kind = b[1];
  int channels = 1;
  bool binary = true;
  switch (kind) {
    case '5': binary = true; break;
    case '2': binary = false; break;
    case '6': binary = true; channels = 3; break;
    case '3': binary = false; channels = 3; break;
    default:
      return fail(error, name + ": P" + std::string(1, kind) +
                             " images (PBM) are not supported; convert to an 8-bit grayscale PGM (P5)");
  }
  pos = 2;
  long w = 0, h = 0, maxval = 0;
  if (!read_uint("width", &w) || !read_uint("height", &h) || !read_uint("maxval", &maxval)) return false;
  if (w <= 0 || h <= 0 || static_cast<std::size_t>(w) * static_cast<std::size_t>(h) > CostmapGeometry::kMaxCells)
    return fail(error, name + ": image size " + std::to_string(w) + " x " + std::to_string(h) +
                           " pixels: both must be > 0 and the product at most 2^28");
  if (maxval <= 0 || maxval > 255)
    return fail(error, name + ": PGM maxval " + std::to_string(maxval) +
                           ": only 8-bit images (maxval 1..255) are supported; convert to 8 bits");
  Image img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.channels = channels;
  img.maxval = static_cast<int>(maxval);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * channels;
  img.pixels.resize(n);
  if (binary) {
    if (pos >= b.size() || !std::isspace(static_cast<unsigned char>(b[pos])))
      return fail(error, where(pos) + ": PGM header: expected one whitespace after maxval");
    ++pos;
    if (b.size() - pos < n)
      return fail(error, name + ": image data truncated: " + std::to_string(w) + " x " +
                             std::to_string(h) + " pixels need " + std::to_string(n) +
                             " bytes, the file has " + std::to_string(b.size() - pos) +
                             "; the header's size does not match the data (re-export the map)");
    std::memcpy(img.pixels.data(), b.data() + pos, n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      skip_ws();
      if (pos >= b.size())
        return fail(error, name + ": image data truncated: expected " + std::to_string(n) +
                               " pixel values, found " + std::to_string(i) +
                               "; the header's size does not match the data");
      const std::size_t start = pos;
      long v = 0;
      while (pos < b.size() && std::isdigit(static_cast<unsigned char>(b[pos])) && v <= 65535)
        v = v * 10 + (b[pos++] - '0');
      if (pos == start)
        return fail(error, where(start) + ": PGM pixel " + std::to_string(i) +
                               ": expected a number; the file is not a valid PGM");
      if (v > maxval)
        return fail(error, where(start) + ": PGM pixel value " + std::to_string(v) +
                               " exceeds maxval " + std::to_string(maxval));
      img.pixels[i] = static_cast<std::uint8_t>(v);
    }
  }
  *out = std::move(img);
  return true;
}

bool load_image(const std::string& path, Image* out, std::string* error) {
  std::string bytes;
  if (!read_file(path, &bytes))
    return fail(error, path + ": map image missing or unreadable; check 'image' in the map YAML");
  static const unsigned char kPngMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const bool is_png = bytes.size() >= 8 && std::memcmp(bytes.data(), kPngMagic, 8) == 0;
  if (!is_png) return parse_pgm(bytes, path, out, error);
#if defined(MPPI_COSTMAP2D_HAS_PNG)
  png_image pi;
  std::memset(&pi, 0, sizeof pi);
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&pi, bytes.data(), bytes.size()))
    return fail(error, path + ": PNG: " + pi.message + "; re-export the image or convert it to PGM");
  if (static_cast<std::size_t>(pi.width) * pi.height > CostmapGeometry::kMaxCells || pi.width == 0 ||
      pi.height == 0) {
    png_image_free(&pi);
    return fail(error, path + ": PNG size " + std::to_string(pi.width) + " x " +
                           std::to_string(pi.height) + " pixels: at most 2^28 pixels");
  }
  const bool color = (pi.format & PNG_FORMAT_FLAG_COLOR) != 0;
  const bool alpha = (pi.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  pi.format = color ? (alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB) : (alpha ? PNG_FORMAT_GA : PNG_FORMAT_GRAY);
  Image img;
  img.width = static_cast<int>(pi.width);
  img.height = static_cast<int>(pi.height);
  img.channels = (color ? 3 : 1) + (alpha ? 1 : 0);
  img.maxval = 255;
  img.pixels.resize(PNG_IMAGE_SIZE(pi));
  if (!png_image_finish_read(&pi, nullptr, img.pixels.data(), 0, nullptr)) {
    const std::string msg = pi.message;
    png_image_free(&pi);
    return fail(error, path + ": PNG: " + msg + "; re-export the image or convert it to PGM");
  }
  *out = std::move(img);
  return true;
#else
  return fail(error, path + ": PNG images are not supported by this build (no libpng); convert "
                            "the map to PGM (e.g. 'convert map.png -colorspace gray map.pgm') "
                            "and point 'image' at it");
#endif
}

void image_to_occupancy(const Image& img, const MapMetadata& meta, OccupancyMap* out) {
  out->meta = meta;
  out->width = img.width;
  out->height = img.height;
  out->data.assign(static_cast<std::size_t>(img.width) * img.height, -1);
  const int ch = img.channels;
  const bool has_alpha = ch == 2 || ch == 4;
  const bool color = ch >= 3;
  const double maxval = img.maxval;
  for (int row = 0; row < img.height; ++row) {
    for (int col = 0; col < img.width; ++col) {
      const std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(row) * img.width + col) * ch];
      // Nav2 averages R, G, B (a gray pixel has R = G = B), plus the opacity in
      // trinary mode when the image has an alpha channel.
      double sum = color ? double(p[0]) + p[1] + p[2] : 3.0 * p[0];
      int n = 3;
      const std::uint8_t a = has_alpha ? p[ch - 1] : 255;
      if (meta.mode == MapMode::kTrinary && has_alpha) {
        sum += a;
        ++n;
      }
      const double shade = sum / n / maxval;
      const double occ = meta.negate ? shade : 1.0 - shade;
      std::int8_t cell = -1;
      switch (meta.mode) {
        case MapMode::kTrinary:
          if (meta.occupied_thresh < occ) cell = 100;
          else if (occ < meta.free_thresh) cell = 0;
          else cell = -1;
          break;
        case MapMode::kScale:
          if (a != 255) cell = -1;
          else if (meta.occupied_thresh < occ) cell = 100;
          else if (occ < meta.free_thresh) cell = 0;
          else
            cell = static_cast<std::int8_t>(std::rint((occ - meta.free_thresh) /
                                                      (meta.occupied_thresh - meta.free_thresh) * 100.0));
          break;
        case MapMode::kRaw: {
          const double v = std::round(shade * 255.0);
          cell = (v >= 0.0 && v <= 100.0) ? static_cast<std::int8_t>(v) : -1;
          break;
        }
      }
      out->data[static_cast<std::size_t>(img.height - 1 - row) * img.width + col] = cell;
    }
  }
}

bool load_occupancy_map(const std::string& yaml_path, OccupancyMap* out, std::string* error) {
  MapMetadata meta;
  if (!load_map_yaml(yaml_path, &meta, error)) return false;
  Image img;
  if (!load_image(meta.image_path, &img, error)) return false;
  image_to_occupancy(img, meta, out);
  return true;
}

bool StaticLayerOptions::validate(std::string* error) const {
  if (lethal_threshold < 0 || lethal_threshold > 100)
    return fail(error, "lethal_threshold " + std::to_string(lethal_threshold) +
                           ": must be in [0, 100] (an occupancy percentage)");
  if (unknown_cost_value < -1 || unknown_cost_value > 255)
    return fail(error, "unknown_cost_value " + std::to_string(unknown_cost_value) +
                           ": must be in [-1, 255] (-1 is the OccupancyGrid's unknown)");
  return true;
}

std::uint8_t interpret_value(std::uint8_t value, const StaticLayerOptions& o) {
  const std::uint8_t unknown = static_cast<std::uint8_t>(o.unknown_cost_value);
  if (value == unknown) return o.track_unknown_space ? NO_INFORMATION : FREE_SPACE;
  if (value >= o.lethal_threshold) return LETHAL_OBSTACLE;
  if (o.trinary_costmap) return FREE_SPACE;
  const double scale = static_cast<double>(value) / o.lethal_threshold;
  return static_cast<std::uint8_t>(scale * LETHAL_OBSTACLE);
}

bool occupancy_to_costmap(const OccupancyMap& map, const StaticLayerOptions& o, Costmap2D* out,
                          std::string* error) {
  if (!o.validate(error)) return false;
  if (std::fabs(map.meta.origin[2]) > 1e-9) {
    std::ostringstream os;
    os << map.meta.image_path << ": origin yaw " << map.meta.origin[2]
       << " rad: the costmap is axis-aligned; rotate the image and set the origin yaw to 0";
    return fail(error, os.str());
  }
  CostmapGeometry g;
  g.nx = map.width;
  g.ny = map.height;
  g.resolution = map.meta.resolution;
  g.origin_x = map.meta.origin[0];
  g.origin_y = map.meta.origin[1];
  std::string why;
  if (!g.IsValid(&why)) return fail(error, map.meta.image_path + ": " + why);
  if (map.data.size() != static_cast<std::size_t>(g.nx) * g.ny)
    return fail(error, map.meta.image_path + ": occupancy data has " + std::to_string(map.data.size()) +
                           " cells, the size says " + std::to_string(static_cast<std::size_t>(g.nx) * g.ny));
  out->reset(g, FREE_SPACE);
  std::uint8_t* d = out->mutable_data();
  for (std::size_t i = 0; i < map.data.size(); ++i)
    d[i] = interpret_value(static_cast<std::uint8_t>(map.data[i]), o);
  out->mark_all_dirty();
  return true;
}

bool load_costmap(const std::string& yaml_path, const StaticLayerOptions& o, Costmap2D* out,
                  std::string* error) {
  OccupancyMap m;
  if (!load_occupancy_map(yaml_path, &m, error)) return false;
  return occupancy_to_costmap(m, o, out, error);
}

}  // namespace costmap2d
}  // namespace mppi
