// mppi/ground_world/lidar.hpp - a simulated 2D LiDAR and the mapper of its scans.
//
// Part of the ground world library (libs/ground_world, docs/ground_world.md).
// Lidar2D casts `beams` rays from its mount pose against the exact World2D.
// Ranges follow REP 117: a return within [min_range, max_range] is its
// distance, +infinity means nothing within max_range, -infinity an object
// nearer than min_range. Gaussian range noise (returns only) is seeded and
// counter based: beam b of scan s uses Philox4x32-10 (mppi/philox.hpp) with
// key = seed and counter {b, lo32(s), hi32(s), 0x4C494452 ("LIDR")}, the
// first normal of philox::box_muller on its first two words; a noisy return
// is clamped to [min_range, max_range]. The same seed and scan index give the
// same scan in every run. scan() allocates nothing after configure().
//
// ScanMapper integrates a scan into an observed one-layer VoxelGrid (cells
// start unknown, -1): every cell a beam passes before its return becomes free,
// the cell of the return occupied; a +infinity beam clears up to max_range
// and marks nothing; a -infinity or NaN beam changes nothing. All beams clear
// first, then all returns mark, so a beam grazing a cell that another beam
// hit does not erase it. Writes go through VoxelGrid::set() (changes tracked).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/ground_world/world2d.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace ground_world {

struct LidarParams {
  int beams = 360;                        ///< rays per scan (>= 1)
  double fov = 6.283185307179586;         ///< field of view (0, 2 pi] [rad], centred on the sensor's x axis
  double min_range = 0.05;                ///< nearest detectable return [m] (>= 0, < max_range)
  double max_range = 10.0;                ///< farthest return [m] (> 0)
  double noise_stddev = 0.0;              ///< Gaussian range noise, standard deviation [m] (>= 0)
  Pose2 mount;                            ///< sensor pose in the robot frame [m, rad]
  std::uint64_t seed = 0;                 ///< noise stream
  /// One line "lidar <param>: cause; fix" for the first bad value.
  bool validate(std::string* error) const;
};

class Lidar2D {
 public:
  Lidar2D() = default;
  /// Validates and sets up the beam table and the range buffer. False + the
  /// one-line reason, the sensor unchanged.
  bool configure(const LidarParams& params, std::string* error);
  bool configured() const { return !ranges_.empty(); }

  const LidarParams& params() const { return params_; }
  int beams() const { return params_.beams; }
  /// Beam b points at angle_min() + b * angle_increment() in the sensor frame.
  /// A full circle (fov = 2 pi) has no repeated beam: increment fov / beams;
  /// otherwise the beams span the fov end to end: fov / (beams - 1).
  double angle_min() const { return angle_min_; }
  double angle_increment() const { return angle_increment_; }
  double beam_angle(int b) const { return angle_min_ + b * angle_increment_; }
  /// cos and sin of beam_angle(b) (from the table set up by configure()).
  double beam_cos(int b) const { return cos_[static_cast<std::size_t>(b)]; }
  double beam_sin(int b) const { return sin_[static_cast<std::size_t>(b)]; }

  /// The sensor's pose in the world for a robot at `robot`.
  Pose2 sensor_pose(const Pose2& robot) const;

  /// One scan from a robot at `robot`, noise of scan number `scan_index`.
  /// Returns ranges() (beams() values, see the header comment for the
  /// infinities); ids of the obstacles hit are in hit_ids() (World2D::kNone for none).
  const float* scan(const World2D& world, const Pose2& robot, std::uint64_t scan_index);
  /// Same with an internal scan counter starting at 0 (incremented per call).
  const float* scan(const World2D& world, const Pose2& robot) { return scan(world, robot, next_scan_++); }

  const std::vector<float>& ranges() const { return ranges_; }
  const std::vector<int>& hit_ids() const { return hit_ids_; }

 private:
  LidarParams params_;
  double angle_min_ = 0.0, angle_increment_ = 0.0;
  std::vector<double> cos_, sin_;  ///< beam directions in the sensor frame
  std::vector<float> ranges_;
  std::vector<int> hit_ids_;
  std::uint64_t next_scan_ = 0;
};

class ScanMapper {
 public:
  /// What one integrate() changed.
  struct Stats {
    std::size_t freed = 0;     ///< cell writes to free (that changed the cell)
    std::size_t occupied = 0;  ///< cell writes to occupied (that changed the cell)
  };
  /// The grid must have one layer; one-line reason otherwise.
  static bool check_grid(const VoxelGrid& grid, std::string* error);
  /// A fresh observed map: the geometry (nz must be 1), every cell unknown.
  static bool make_observed(const GridGeometry& geometry, VoxelGrid* grid, std::string* error);

  /// Integrates `ranges` (lidar.beams() values, e.g. lidar.ranges()) taken
  /// from a robot at `robot`. False + reason (grid not one layer) with the
  /// grid unchanged. Allocates nothing.
  bool integrate(const Lidar2D& lidar, const Pose2& robot, const float* ranges, VoxelGrid* grid,
                 Stats* stats, std::string* error) const;
  bool integrate(const Lidar2D& lidar, const Pose2& robot, VoxelGrid* grid, std::string* error) const {
    return integrate(lidar, robot, lidar.ranges().data(), grid, nullptr, error);
  }
};

}  // namespace ground_world
}  // namespace mppi
