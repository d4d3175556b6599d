// mppi/types.hpp - value types shared by all plugin kinds.
//
// Batch layout (structure of arrays). The optimizer works on blocks of
// `lanes` rollouts at a time (a fixed block size that does not depend on the
// number of threads, so results are bit-identical for any thread count).
// Within a block, element i of the state at step t for lane l lives at
//     data[(t * dim + i) * stride + l]
// so that the innermost loop over lanes is contiguous and vectorises.
// The same layout is used on the GPU with stride = padded K.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mppi {

/// A strided SoA view of a batch of vectors over time:
/// element (t, i, lane) at data[(t * dim + i) * stride + lane].
template <class T>
struct BatchView {
  T* data = nullptr;
  int steps = 0;    ///< number of time steps held
  int dim = 0;      ///< vector size (nx or nu)
  int lanes = 0;    ///< active lanes (rollouts) in this block
  int stride = 0;   ///< distance between consecutive elements, >= lanes
  T* at(int t, int i) const { return data + (static_cast<std::ptrdiff_t>(t) * dim + i) * stride; }
  T& operator()(int t, int i, int lane) const { return at(t, i)[lane]; }
};

/// Meaning of one element of a state or control vector.
struct Element {
  std::string name;   ///< e.g. "x", "phi", "F"
  std::string unit;   ///< e.g. "m", "rad", "N"
  std::string frame;  ///< e.g. "world ENU", "body FLU", "ZXY Euler"
};
struct VectorSpec {
  std::vector<Element> elements;
  int size() const { return static_cast<int>(elements.size()); }
};

/// A pose in the world frame (ENU, z up): position and orientation.
struct Pose {
  std::array<double, 3> position{0, 0, 0};       ///< [m]
  std::array<double, 4> orientation{0, 0, 0, 1};  ///< unit quaternion x, y, z, w
  /// Heading: the rotation about z of `orientation` [rad], in (-pi, pi].
  double yaw() const;
  /// A pose at `p` turned by `yaw` about z.
  static Pose from_yaw(const std::array<double, 3>& p, double yaw);
};

/// The unit quaternion (x, y, z, w) pointing as (x, y, z, w) does, at any
/// scale: the components are divided by the largest first, so neither huge
/// components (whose squares overflow) nor tiny ones (whose squares vanish)
/// leave it off unit length. All zeros (an unset orientation, common on the
/// wire) and any non-finite component give the identity (0, 0, 0, 1).
std::array<double, 4> unit_quaternion(double x, double y, double z, double w);

/// Number of plugin-declared extension values a Reference carries (see
/// ReferenceProvider::extension_names(), mppi/reference.hpp).
inline constexpr int kReferenceExtensionSize = 8;

/// What the costs track, produced every cycle by the pipeline's reference
/// provider (mppi/reference.hpp). Vehicle-agnostic: a goal pose, an optional
/// path, a speed limit, and up to kReferenceExtensionSize named values a
/// provider declares for its domain (looked up once, by name, through
/// InitContext::reference_extension()). The CUDA backend mirrors it in
/// DeviceReference (mppi/cuda.hpp).
struct Reference {
  Pose goal;                      ///< the current goal
  bool goal_orientation = false;  ///< the goal's orientation (heading) is to be reached, not just its position
  double speed_limit = 1.5;       ///< [m/s]
  int goal_index = 0;             ///< index of the current goal in the provider's sequence
  int goal_count = 0;             ///< goals in that sequence (0: none)
  /// Optional path of poses to follow (null, 0: none). Owned by the provider,
  /// valid until its next update(); `path_version` changes whenever the poses do.
  const Pose* path = nullptr;
  int path_size = 0;
  std::uint64_t path_version = 0;
  /// Provider-declared values, by the index InitContext::reference_extension() gives.
  std::array<float, kReferenceExtensionSize> extension{};
};

/// One figure of a run for summary.json (e.g. n_collisions, distance_m).
struct Metric {
  std::string key;
  double value = 0.0;
};

// ---- Neutral message structures -------------------------------------------
// Transports convert between their wire types and these; dynamics plugins
// convert between these and their state/command vectors. No transport knows a
// vehicle model, no dynamics knows a wire format.

struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  double seconds() const { return sec + nanosec * 1e-9; }
  static Stamp from_seconds(double s);
};

/// nav_msgs/Odometry semantics: pose in `frame_id` (world, ENU), twist in
/// `child_frame_id` (body, FLU).
struct OdometryData {
  Stamp stamp;
  std::string frame_id = "world";
  std::string child_frame_id = "base_link";
  std::array<double, 3> position{0, 0, 0};
  std::array<double, 4> orientation{0, 0, 0, 1};  ///< quaternion x, y, z, w
  std::array<double, 3> linear_velocity{0, 0, 0};   ///< body frame
  std::array<double, 3> angular_velocity{0, 0, 0};  ///< body frame
};

/// What a vehicle command becomes on the wire.
enum class CommandType { kActuators, kWrench };
struct ActuatorsData {  ///< actuator_msgs/Actuators
  Stamp stamp;
  std::vector<double> velocity;  ///< actuator velocities (e.g. motor speeds) [rad/s]
  std::vector<double> normalized;
};
struct WrenchData {  ///< geometry_msgs/WrenchStamped
  Stamp stamp;
  std::string frame_id = "base_link";
  std::array<double, 3> force{0, 0, 0};
  std::array<double, 3> torque{0, 0, 0};
};

}  // namespace mppi
