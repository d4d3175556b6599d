// mppi/ground_world/obstacle_file.hpp - YAML obstacle files of ground worlds.
//
// Part of the ground world library (libs/ground_world). The format (all keys
// optional, lengths in metres, angles in radians; docs/ground_world.md):
//
//   bounds: {min: [-5, -10], max: [45, 10], outside: wall}   # outside: free | wall
//   circles:
//     - {center: [5, 2], radius: 0.5}
//   boxes:
//     - {center: [10, 0], size: [2, 1], yaw: 0.3}           # yaw defaults to 0
//   polygons:
//     - {points: [[0, 0], [1, 0], [1, 1]]}                  # simple, >= 3 points
//   forests:                                                # see forest.hpp
//     - {area: {min: [0, -10], max: [40, 10]}, density: 0.1, radius: [0.25, 0.5],
//        min_gap: 0.5, seed: 7, keep_out: [{center: [0, 0], radius: 2}]}
//
// Every error is one line "file:line:col: cause; fix" at the offending value
// (1-based), unknown keys with the nearest valid key suggested.
#pragma once

#include <string>

#include "mppi/ground_world/world2d.hpp"

namespace mppi {
namespace ground_world {

/// Loads a file into *out (replacing its contents). On failure *out is left
/// unchanged and *error holds the one-line message.
bool load_obstacle_file(const std::string& path, World2D* out, std::string* error);

/// The same on text in memory; `name` stands for the file in messages.
bool parse_obstacle_file(const std::string& text, const std::string& name, World2D* out,
                         std::string* error);

}  // namespace ground_world
}  // namespace mppi
