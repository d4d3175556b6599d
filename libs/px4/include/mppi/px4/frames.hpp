// mppi/px4/frames.hpp - PX4's frame conventions and ROS's, converted in one
// place.
//
// PX4 (uXRCE-DDS topics, px4_msgs): world NED (x north, y east, z down), body
// FRD (x forward, y right, z down), quaternions w-first [w, x, y, z] that
// rotate FRD body vectors into the world frame, timestamps in microseconds.
// ROS and the core (OdometryData): world ENU (x east, y north, z up), body FLU
// (x forward, y left, z up), quaternions x, y, z, w (body FLU -> world ENU),
// linear and angular velocity in the body frame.
//
//   NED <-> ENU:  (a, b, c) -> (b, a, -c)        (its own inverse)
//   FRD <-> FLU:  (a, b, c) -> (a, -b, -c)       (its own inverse)
//   q_enu_flu = q_enu_ned * q_ned_frd * q_frd_flu,
//     q_enu_ned = (w 0, x 1/sqrt2, y 1/sqrt2, z 0), q_frd_flu = (w 0, x 1, y 0, z 0).
// A level PX4 vehicle facing north (q = [1, 0, 0, 0]) is, in ENU, yawed +90 deg.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "mppi/types.hpp"

namespace mppi {
namespace px4 {

/// VehicleOdometry frame enums (px4_msgs release/1.16).
enum PoseFrame : std::uint8_t { kPoseFrameUnknown = 0, kPoseFrameNed = 1, kPoseFrameFrd = 2 };
enum VelocityFrame : std::uint8_t {
  kVelocityFrameUnknown = 0, kVelocityFrameNed = 1, kVelocityFrameFrd = 2, kVelocityFrameBodyFrd = 3
};

using Vec3 = std::array<double, 3>;
/// PX4 order: w, x, y, z.
using QuatWxyz = std::array<double, 4>;
/// ROS order: x, y, z, w.
using QuatXyzw = std::array<double, 4>;

Vec3 ned_to_enu(const Vec3& v);
Vec3 enu_to_ned(const Vec3& v);
Vec3 frd_to_flu(const Vec3& v);
Vec3 flu_to_frd(const Vec3& v);
/// Attitude FRD->NED (w-first) to FLU->ENU (x, y, z, w), normalised, w >= 0.
QuatXyzw ned_frd_to_enu_flu(const QuatWxyz& q);
/// Attitude FLU->ENU (x, y, z, w) to FRD->NED (w-first), normalised, w >= 0.
QuatWxyz enu_flu_to_ned_frd(const QuatXyzw& q);
/// v rotated by the unit quaternion q (x, y, z, w): R(q) v.
Vec3 rotate(const QuatXyzw& q, const Vec3& v);
/// R(q)^T v.
Vec3 rotate_inverse(const QuatXyzw& q, const Vec3& v);

/// The fields of px4_msgs/VehicleOdometry that the conversions use.
struct Odometry {
  std::uint64_t timestamp = 0;         ///< [us]
  std::uint64_t timestamp_sample = 0;  ///< [us]
  std::uint8_t pose_frame = kPoseFrameNed;
  std::array<float, 3> position{0, 0, 0};
  std::array<float, 4> q{1, 0, 0, 0};  ///< w, x, y, z
  std::uint8_t velocity_frame = kVelocityFrameNed;
  std::array<float, 3> velocity{0, 0, 0};
  std::array<float, 3> angular_velocity{0, 0, 0};  ///< body FRD [rad/s]
};

/// Why a VehicleOdometry sample was refused.
enum class OdometryError { kNone, kNonFinite, kZeroQuaternion, kNotUnitQuaternion, kPoseFrame, kVelocityFrame };
const char* odometry_error_name(OdometryError e);

/// PX4 odometry -> OdometryData (ENU world, FLU body; its stamp from
/// timestamp_sample, or timestamp when that is 0). Accepts pose_frame NED and
/// velocity_frame NED or BODY_FRD; refuses NaN/inf anywhere it reads (PX4
/// marks invalid fields with NaN), a zero quaternion and one whose norm is
/// off 1 by more than 0.1 (others are normalised). *why: one line.
OdometryError odometry_to_ros(const Odometry& in, OdometryData* out, std::string* why);
/// OdometryData (ENU/FLU) -> PX4 odometry, pose NED, velocity in `velocity_frame`
/// (NED or BODY_FRD), stamped `timestamp_us` (both stamps).
void odometry_from_ros(const OdometryData& in, std::uint64_t timestamp_us, std::uint8_t velocity_frame,
                       Odometry* out);

/// Seconds <-> PX4 microseconds (rounded to the nearest; negative -> 0).
std::uint64_t to_us(double seconds);
double to_seconds(std::uint64_t us);

}  // namespace px4
}  // namespace mppi
