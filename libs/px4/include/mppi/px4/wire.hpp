// mppi/px4/wire.hpp - px4_msgs as they travel (types generated from
// idl/px4_msgs: px4_msgs::msg::dds_::Name_) <-> mppi_px4's structs, and
// PX4's topic names and QoS.
#pragma once

#include <cstdint>
#include <string>

#include "mppi/dds/participant.hpp"
#include "mppi/px4/frames.hpp"
#include "mppi/px4/offboard.hpp"
#include "mppi/px4/vehicle.hpp"
#include "px4_msgs/msg/ActuatorMotorsPubSubTypes.h"
#include "px4_msgs/msg/OffboardControlModePubSubTypes.h"
#include "px4_msgs/msg/VehicleCommandAckPubSubTypes.h"
#include "px4_msgs/msg/VehicleCommandPubSubTypes.h"
#include "px4_msgs/msg/VehicleOdometryPubSubTypes.h"
#include "px4_msgs/msg/VehicleRatesSetpointPubSubTypes.h"
#include "px4_msgs/msg/VehicleStatusPubSubTypes.h"
#include "px4_msgs/msg/VehicleThrustSetpointPubSubTypes.h"
#include "px4_msgs/msg/VehicleTorqueSetpointPubSubTypes.h"

namespace mppi {
namespace px4 {

/// The DDS topic of a PX4 uXRCE-DDS topic: "rt/<ns>/fmu/<dir>/<name>" ("rt/fmu/..." without a namespace);
/// `name` carries the message's version suffix where it has one (vehicle_status_v1 on v1.16).
std::string topic(const std::string& ns, const std::string& dir_and_name);

/// PX4's writers (fmu/out) are best effort and transient local; a reader of
/// them must be best effort (the sensor-data profile: best effort, volatile, depth 5).
dds::QosSpec reader_qos();
/// PX4's readers (fmu/in) are best effort and volatile: any writer QoS
/// matches; ours are best effort, volatile, keep last 1 (a late setpoint is useless).
dds::QosSpec writer_qos();
/// What PX4 publishes (mppi_sim --px4): best effort, transient local, keep last 1.
dds::QosSpec px4_writer_qos();

void from_wire(const px4_msgs::msg::dds_::VehicleOdometry_& in, Odometry* out);
void to_wire(const Odometry& in, px4_msgs::msg::dds_::VehicleOdometry_* out);
void from_wire(const px4_msgs::msg::dds_::VehicleStatus_& in, Status* out);
void to_wire(const Status& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::VehicleStatus_* out);
void from_wire(const px4_msgs::msg::dds_::OffboardControlMode_& in, ControlModeFlags* out);
void to_wire(const ControlModeFlags& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::OffboardControlMode_* out);
/// A vehicle command as the guide sends it: target/source system and component 1, from_external.
void to_wire(const VehicleCommandOut& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::VehicleCommand_* out);

}  // namespace px4
}  // namespace mppi
