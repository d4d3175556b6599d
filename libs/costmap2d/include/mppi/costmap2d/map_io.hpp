// mppi/costmap2d/map_io.hpp - ROS 2 map_server maps (YAML + image) and Nav2's
// static layer conversion to costmap values.
//
// The YAML (nav2_map_server's keys):
//   image: map.pgm            required; relative to the YAML's folder unless absolute
//   resolution: 0.05          required [m/pixel], > 0
//   origin: [x, y, yaw]       required; world pose of the lower-left pixel [m, m, rad]
//   negate: 0                 optional (0/1 or true/false), default 0
//   occupied_thresh: 0.65     required, in [0, 1]
//   free_thresh: 0.196        required, in [0, 1], <= occupied_thresh
//   mode: trinary             optional: trinary | scale | raw, default trinary
// Pixels (as nav2_map_server's loadMapFromFile): image row 0 is the top (max
// y), so pixel (col, row) is cell (col, height - 1 - row). shade = v / maxval
// (average of R, G, B for colour; in trinary mode an alpha channel's opacity
// joins the average), occ = negate ? shade : 1 - shade, then
//   trinary: occ > occupied_thresh -> 100, occ < free_thresh -> 0, else -1
//   scale:   transparent -> -1, occ > occupied_thresh -> 100, occ < free_thresh -> 0,
//            else rint((occ - free) / (occupied - free) * 100)
//   raw:     round(shade * 255) in [0, 100] -> that value, else -1
// The result is an OccupancyGrid's data (-1 unknown, 0..100).
//
// Images: PGM (P2 and P5, maxval <= 255; colour P3/P6 too) always; PNG when built with libpng
// (MPPI_COSTMAP2D_HAS_PNG), else a one-line error saying to convert to PGM.
// Errors are one line: "file:line:col: cause; fix" for YAML problems, the
// image path and the cause for image problems.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"

namespace mppi {
namespace costmap2d {

enum class MapMode { kTrinary, kScale, kRaw };

struct MapMetadata {
  std::string image;          ///< as written in the YAML
  std::string image_path;     ///< resolved path
  double resolution = 0.0;    ///< [m/pixel]
  double origin[3] = {0, 0, 0};  ///< x [m], y [m], yaw [rad]
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  MapMode mode = MapMode::kTrinary;
};

/// An OccupancyGrid as map_server publishes it: data row-major from the
/// minimum y (row 0 of data is the image's bottom row).
struct OccupancyMap {
  MapMetadata meta;
  int width = 0, height = 0;
  std::vector<std::int8_t> data;  ///< -1 unknown, 0..100
};

/// A decoded 8-bit image: `channels` = 1 (gray), 2 (gray + alpha), 3 (RGB) or
/// 4 (RGBA); pixels row-major from the top row; maxval is the PGM maxval (255
/// for PNG).
struct Image {
  int width = 0, height = 0, channels = 1, maxval = 255;
  std::vector<std::uint8_t> pixels;
};

/// True when this build reads PNG images.
bool png_supported();

bool parse_map_yaml(const std::string& text, const std::string& name, MapMetadata* out,
                    std::string* error);
bool load_map_yaml(const std::string& path, MapMetadata* out, std::string* error);
/// PGM (P2/P5) or PNG by content (magic bytes), not by extension.
bool load_image(const std::string& path, Image* out, std::string* error);
/// PGM text or bytes already in memory; `name` is used in error messages.
bool parse_pgm(const std::string& bytes, const std::string& name, Image* out, std::string* error);
/// Image -> OccupancyGrid data (nav2_map_server's pixel rules above).
void image_to_occupancy(const Image& img, const MapMetadata& meta, OccupancyMap* out);
/// YAML + image -> OccupancyMap. On failure *out is unchanged.
bool load_occupancy_map(const std::string& yaml_path, OccupancyMap* out, std::string* error);

/// Nav2's StaticLayer parameters (names and defaults as Nav2's).
struct StaticLayerOptions {
  int lethal_threshold = 100;       ///< occupancy >= this -> LETHAL_OBSTACLE; in [0, 100]
  int unknown_cost_value = -1;      ///< occupancy value meaning unknown (-1 -> 255 as uint8)
  bool trinary_costmap = true;      ///< false: values below the threshold are graded
  bool track_unknown_space = true;  ///< unknown -> NO_INFORMATION (else FREE_SPACE)
  bool validate(std::string* error) const;
};

/// Nav2's StaticLayer::interpretValue for one OccupancyGrid value (as uint8:
/// -1 is 255): unknown -> 255 or 0, >= lethal_threshold -> 254, trinary -> 0,
/// else (uint8)(value / lethal_threshold * 254).
std::uint8_t interpret_value(std::uint8_t value, const StaticLayerOptions& o);

/// OccupancyMap -> Costmap2D (geometry from the map: width x height cells,
/// resolution, origin x/y). A non-zero origin yaw is an error (the costmap is
/// axis-aligned). Cells are recorded dirty as with reset().
bool occupancy_to_costmap(const OccupancyMap& map, const StaticLayerOptions& o, Costmap2D* out,
                          std::string* error);
/// load_occupancy_map() then occupancy_to_costmap().
bool load_costmap(const std::string& yaml_path, const StaticLayerOptions& o, Costmap2D* out,
                  std::string* error);

}  // namespace costmap2d
}  // namespace mppi
