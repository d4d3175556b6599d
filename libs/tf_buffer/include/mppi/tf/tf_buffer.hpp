// mppi/tf/tf_buffer.hpp - a small transform buffer with tf2's semantics, no
// ROS needed: what /tf and /tf_static (tf2_msgs/TFMessage) carry, kept for a
// bounded time, looked up between any two connected frames at a time.
//
// Conventions (tf2's): a transform stored for (parent, child) maps
// coordinates in `child` into `parent` (p_parent = R * p_child + t);
// lookup(target, source, t) gives the transform that maps `source`
// coordinates into `target` at time t, through the tree (for example
// map -> odom -> base_link). Quaternions are (x, y, z, w).
//
// Time: each dynamic edge keeps its samples of the last `cache_time` seconds
// (measured from its newest sample) and at most `max_samples_per_edge` of
// them. A lookup between two samples interpolates (translation linearly,
// rotation by slerp). A time after an edge's newest sample is answered with
// that sample when it is at most `tolerance` older than the time asked for,
// else refused as stale ("is X s older than requested"); a time before the
// oldest sample is refused likewise. Static edges (/tf_static) hold for any
// time. Time 0 means "the latest time every edge of the chain has" (tf2's
// TimePointZero).
//
// Bad input: empty or equal frame names, a NaN or infinite number, a
// quaternion whose norm is not within 1 +- 0.1 (it is normalised
// otherwise), a sample older than the cache, more than `max_frames` frames,
// or an edge that would close a loop: refused with a one-line reason, counted
// (refused()), nothing stored. A child that gets a new parent keeps only the
// new parent's samples.
//
// Threads: every call may come from any thread (one mutex); none belongs in
// a hot path.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace mppi {
namespace tf {

/// A rigid transform: p_parent = rotate(q, p_child) + translation.
struct Transform {
  std::array<double, 3> translation{0, 0, 0};
  std::array<double, 4> rotation{0, 0, 0, 1};  ///< x, y, z, w (unit)

  static Transform identity() { return {}; }
  /// From a planar pose (x, y, yaw).
  static Transform planar(double x, double y, double yaw);
  /// this * o: first o, then this (maps o's child into this' parent).
  Transform operator*(const Transform& o) const;
  Transform inverse() const;
  std::array<double, 3> apply(const std::array<double, 3>& p) const;
  /// Yaw (rotation about z) of the rotation [rad].
  double yaw() const;
};

/// Slerp of unit quaternions (the short way), s in [0, 1].
std::array<double, 4> slerp(const std::array<double, 4>& a, const std::array<double, 4>& b, double s);
/// a at s = 0, b at s = 1: translation linear, rotation slerp.
Transform interpolate(const Transform& a, const Transform& b, double s);

struct TfBufferOptions {
  double cache_time = 10.0;             ///< seconds of samples kept per dynamic edge
  std::size_t max_samples_per_edge = 1000;
  std::size_t max_frames = 1000;        ///< frames known at most (a flood of names is refused)
  double tolerance = 0.2;               ///< a lookup may use a sample this much older than asked [s]
};

class TfBuffer {
 public:
  explicit TfBuffer(const TfBufferOptions& options = {});

  /// Stores one sample of parent -> child (a leading '/' of either name is
  /// dropped, as tf2 does). False + one line in *why (may be null), counted.
  bool set_transform(const std::string& parent, const std::string& child, double stamp, const Transform& t,
                     bool is_static, std::string* why);

  /// The transform mapping `source` coordinates into `target` at time `time`
  /// (0: the latest common time). *stamp (may be null) gets the time used.
  /// False + one line in *why: unknown frame, frames not connected, stale
  /// or too old a time.
  bool lookup(const std::string& target, const std::string& source, double time, Transform* out,
              std::string* why, double* stamp = nullptr) const;

  /// Whether `frame` is known (as a parent or a child).
  bool has_frame(const std::string& frame) const;
  /// The parent of `child` ("" for a root or an unknown frame).
  std::string parent_of(const std::string& child) const;
  std::size_t frame_count() const;
  std::uint64_t refused() const;
  std::uint64_t stored() const;
  void clear();
  const TfBufferOptions& options() const { return options_; }

 private:
  struct Sample {
    double stamp;
    Transform t;
  };
  struct Edge {
    std::string parent;
    bool is_static = false;
    std::deque<Sample> samples;  // by stamp; one sample for a static edge
  };
  static std::string strip(const std::string& f);
  bool refuse(std::string* why, const std::string& text) const;
  // Transform child -> parent of the edge at `time` (locked).
  bool edge_at(const std::string& child, const Edge& e, double time, Transform* out, std::string* why) const;
  // Newest and oldest times an edge can answer (static: +-inf).
  static double newest(const Edge& e);

  TfBufferOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, Edge> edges_;  // by child
  std::map<std::string, int> frames_;  // every name seen (parents too)
  mutable std::uint64_t refused_ = 0;
  std::uint64_t stored_ = 0;
};

}  // namespace tf
}  // namespace mppi
