// frames.cpp - see mppi/px4/frames.hpp.
#include "mppi/px4/frames.hpp"

#include <cmath>
#include <cstring>

namespace mppi {
namespace px4 {
namespace {

constexpr double kHalfSqrt2 = 0.70710678118654752440;

// Finite by the bit pattern (safe under -ffast-math).
bool finite(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return ((b >> 52) & 0x7ff) != 0x7ff;
}

// Hamilton product of (w, x, y, z) quaternions.
QuatWxyz mul(const QuatWxyz& a, const QuatWxyz& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

QuatWxyz canonical(QuatWxyz q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double s = (q[0] < 0 ? -1.0 : 1.0) / n;
  for (double& c : q) c *= s;
  return q;
}

const QuatWxyz kEnuNed{0.0, kHalfSqrt2, kHalfSqrt2, 0.0};  // its own inverse up to sign
const QuatWxyz kFrdFlu{0.0, 1.0, 0.0, 0.0};

}  // namespace

Vec3 ned_to_enu(const Vec3& v) { return {v[1], v[0], -v[2]}; }
Vec3 enu_to_ned(const Vec3& v) { return {v[1], v[0], -v[2]}; }
Vec3 frd_to_flu(const Vec3& v) { return {v[0], -v[1], -v[2]}; }
Vec3 flu_to_frd(const Vec3& v) { return {v[0], -v[1], -v[2]}; }

QuatXyzw ned_frd_to_enu_flu(const QuatWxyz& q) {
  const QuatWxyz r = canonical(mul(mul(kEnuNed, q), kFrdFlu));
  return {r[1], r[2], r[3], r[0]};
}

QuatWxyz enu_flu_to_ned_frd(const QuatXyzw& q) {
  // q_ned_frd = q_ned_enu * q_enu_flu * q_flu_frd; both fixed rotations are 180 deg turns (self-inverse).
  return canonical(mul(mul(kEnuNed, QuatWxyz{q[3], q[0], q[1], q[2]}), kFrdFlu));
}

Vec3 rotate(const QuatXyzw& q, const Vec3& v) {
  const QuatWxyz a{q[3], q[0], q[1], q[2]}, c{q[3], -q[0], -q[1], -q[2]};
  const QuatWxyz r = mul(mul(a, QuatWxyz{0.0, v[0], v[1], v[2]}), c);
  return {r[1], r[2], r[3]};
}

Vec3 rotate_inverse(const QuatXyzw& q, const Vec3& v) { return rotate({-q[0], -q[1], -q[2], q[3]}, v); }

const char* odometry_error_name(OdometryError e) {
  switch (e) {
    case OdometryError::kNone: return "none";
    case OdometryError::kNonFinite: return "non_finite";
    case OdometryError::kZeroQuaternion: return "zero_quaternion";
    case OdometryError::kNotUnitQuaternion: return "not_unit_quaternion";
    case OdometryError::kPoseFrame: return "pose_frame";
    case OdometryError::kVelocityFrame: return "velocity_frame";
  }
  return "?";
}

OdometryError odometry_to_ros(const Odometry& in, OdometryData* out, std::string* why) {
  auto fail = [&](OdometryError e, const std::string& m) {
    if (why) *why = m;
    return e;
  };
  if (in.pose_frame != kPoseFrameNed)
    return fail(OdometryError::kPoseFrame,
                "pose_frame " + std::to_string(in.pose_frame) +
                    " is not NED (1): world FRD (2) has an arbitrary heading and UNKNOWN (0) no frame");
  if (in.velocity_frame != kVelocityFrameNed && in.velocity_frame != kVelocityFrameBodyFrd)
    return fail(OdometryError::kVelocityFrame, "velocity_frame " + std::to_string(in.velocity_frame) +
                                                   " is neither NED (1) nor BODY_FRD (3)");
  for (float v : in.position)
    if (!finite(v)) return fail(OdometryError::kNonFinite, "position holds NaN or inf (invalid in PX4)");
  for (float v : in.q)
    if (!finite(v)) return fail(OdometryError::kNonFinite, "quaternion holds NaN or inf (invalid in PX4)");
  for (float v : in.velocity)
    if (!finite(v)) return fail(OdometryError::kNonFinite, "velocity holds NaN or inf (invalid in PX4)");
  for (float v : in.angular_velocity)
    if (!finite(v)) return fail(OdometryError::kNonFinite, "angular_velocity holds NaN or inf (invalid in PX4)");
  const double n = std::sqrt(double(in.q[0]) * in.q[0] + double(in.q[1]) * in.q[1] + double(in.q[2]) * in.q[2] +
                             double(in.q[3]) * in.q[3]);
  if (!(n > 1e-6)) return fail(OdometryError::kZeroQuaternion, "zero quaternion");
  if (std::fabs(n - 1.0) > 0.1)
    return fail(OdometryError::kNotUnitQuaternion, "quaternion norm " + std::to_string(n) + " is not 1 (+-0.1)");
  out->stamp = Stamp::from_seconds(to_seconds(in.timestamp_sample ? in.timestamp_sample : in.timestamp));
  out->position = ned_to_enu({in.position[0], in.position[1], in.position[2]});
  out->orientation = ned_frd_to_enu_flu({in.q[0], in.q[1], in.q[2], in.q[3]});
  const Vec3 v{in.velocity[0], in.velocity[1], in.velocity[2]};
  out->linear_velocity = in.velocity_frame == kVelocityFrameBodyFrd
                             ? frd_to_flu(v)
                             : rotate_inverse(out->orientation, ned_to_enu(v));
  out->angular_velocity = frd_to_flu({in.angular_velocity[0], in.angular_velocity[1], in.angular_velocity[2]});
  return OdometryError::kNone;
}

void odometry_from_ros(const OdometryData& in, std::uint64_t timestamp_us, std::uint8_t velocity_frame,
                       Odometry* out) {
  out->timestamp = out->timestamp_sample = timestamp_us;
  out->pose_frame = kPoseFrameNed;
  const Vec3 p = enu_to_ned(in.position);
  const QuatWxyz q = enu_flu_to_ned_frd(in.orientation);
  const Vec3 v = velocity_frame == kVelocityFrameBodyFrd ? flu_to_frd(in.linear_velocity)
                                                         : enu_to_ned(rotate(in.orientation, in.linear_velocity));
  const Vec3 w = flu_to_frd(in.angular_velocity);
  out->velocity_frame = velocity_frame == kVelocityFrameBodyFrd ? kVelocityFrameBodyFrd : kVelocityFrameNed;
  for (int i = 0; i < 3; ++i) {
    out->position[i] = static_cast<float>(p[i]);
    out->velocity[i] = static_cast<float>(v[i]);
    out->angular_velocity[i] = static_cast<float>(w[i]);
  }
  for (int i = 0; i < 4; ++i) out->q[i] = static_cast<float>(q[i]);
}

std::uint64_t to_us(double seconds) {
  if (!(seconds > 0)) return 0;
  return static_cast<std::uint64_t>(std::llround(seconds * 1e6));
}
double to_seconds(std::uint64_t us) { return static_cast<double>(us) * 1e-6; }

}  // namespace px4
}  // namespace mppi
