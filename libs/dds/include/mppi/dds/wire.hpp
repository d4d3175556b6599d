// mppi/dds/wire.hpp - conversions between the ROS 2 wire types (generated
// from idl/) and the core's neutral message structures, and the checks every
// received number goes through.
#pragma once

#include <string>

#include "mppi/types.hpp"

namespace nav_msgs { namespace msg { namespace dds_ { class Odometry_; } } }
namespace actuator_msgs { namespace msg { namespace dds_ { class Actuators_; } } }
namespace geometry_msgs { namespace msg { namespace dds_ { class WrenchStamped_; class PoseStamped_; } } }
namespace builtin_interfaces { namespace msg { namespace dds_ { class Time_; } } }

namespace mppi {
namespace dds {

void to_wire(const OdometryData& in, nav_msgs::msg::dds_::Odometry_* out);
void from_wire(const nav_msgs::msg::dds_::Odometry_& in, OdometryData* out);
/// header.frame_id is "base_link"; `position` is left empty.
void to_wire(const ActuatorsData& in, actuator_msgs::msg::dds_::Actuators_* out);
void from_wire(const actuator_msgs::msg::dds_::Actuators_& in, ActuatorsData* out);
void to_wire(const WrenchData& in, geometry_msgs::msg::dds_::WrenchStamped_* out);
void from_wire(const geometry_msgs::msg::dds_::WrenchStamped_& in, WrenchData* out);
void to_wire(const Stamp& in, builtin_interfaces::msg::dds_::Time_* out);
Stamp from_wire(const builtin_interfaces::msg::dds_::Time_& in);

/// Checks every number of an Odometry message for NaN/inf (bit pattern, safe
/// under -ffast-math) and the quaternion's norm (within 1 +- 0.1).
bool odometry_finite(const OdometryData& o, std::string* why);
/// False for NaN and +-inf, judged from the bit pattern.
bool finite_bits(double v);
/// A time whose nanosec is a fraction of a second (< 1e9).
bool stamp_valid(const builtin_interfaces::msg::dds_::Time_& t);
/// The wire-level checks of an Odometry sample beyond odometry_finite():
/// header.stamp valid (stamp_valid) and both covariances finite.
bool odometry_wire_valid(const nav_msgs::msg::dds_::Odometry_& m, std::string* why);

}  // namespace dds
}  // namespace mppi
