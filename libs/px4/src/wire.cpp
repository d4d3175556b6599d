// wire.cpp - see mppi/px4/wire.hpp.
#include "mppi/px4/wire.hpp"

namespace mppi {
namespace px4 {

std::string topic(const std::string& ns, const std::string& dir_and_name) {
  std::string n = ns;
  while (!n.empty() && n.front() == '/') n.erase(n.begin());
  while (!n.empty() && n.back() == '/') n.pop_back();
  std::string rest = dir_and_name;
  while (!rest.empty() && rest.front() == '/') rest.erase(rest.begin());
  return n.empty() ? "rt/" + rest : "rt/" + n + "/" + rest;
}

dds::QosSpec reader_qos() {
  dds::QosSpec q;
  q.reliable = false;
  q.depth = 5;
  return q;
}
dds::QosSpec writer_qos() {
  dds::QosSpec q;
  q.reliable = false;
  q.depth = 1;
  return q;
}
dds::QosSpec px4_writer_qos() {
  dds::QosSpec q;
  q.reliable = false;
  q.depth = 1;
  q.transient_local = true;
  return q;
}

void from_wire(const px4_msgs::msg::dds_::VehicleOdometry_& in, Odometry* out) {
  out->timestamp = in.timestamp();
  out->timestamp_sample = in.timestamp_sample();
  out->pose_frame = in.pose_frame();
  out->position = in.position();
  out->q = in.q();
  out->velocity_frame = in.velocity_frame();
  out->velocity = in.velocity();
  out->angular_velocity = in.angular_velocity();
}

void to_wire(const Odometry& in, px4_msgs::msg::dds_::VehicleOdometry_* out) {
  out->timestamp(in.timestamp);
  out->timestamp_sample(in.timestamp_sample);
  out->pose_frame(in.pose_frame);
  out->position(in.position);
  out->q(in.q);
  out->velocity_frame(in.velocity_frame);
  out->velocity(in.velocity);
  out->angular_velocity(in.angular_velocity);
  out->position_variance({0.f, 0.f, 0.f});
  out->orientation_variance({0.f, 0.f, 0.f});
  out->velocity_variance({0.f, 0.f, 0.f});
  out->reset_counter(0);
  out->quality(0);
}

void from_wire(const px4_msgs::msg::dds_::VehicleStatus_& in, Status* out) {
  out->arming_state = in.arming_state();
  out->nav_state = in.nav_state();
  out->failsafe = in.failsafe();
  out->pre_flight_checks_pass = in.pre_flight_checks_pass();
}

void to_wire(const Status& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::VehicleStatus_* out) {
  out->timestamp(timestamp_us);
  out->arming_state(in.arming_state);
  out->nav_state(in.nav_state);
  out->nav_state_user_intention(in.nav_state);
  out->nav_state_timestamp(timestamp_us);
  out->failsafe(in.failsafe);
  out->pre_flight_checks_pass(in.pre_flight_checks_pass);
  out->vehicle_type(1);  // VEHICLE_TYPE_ROTARY_WING
  out->system_type(2);   // MAV_TYPE_QUADROTOR
  out->system_id(1);
  out->component_id(1);
}

void from_wire(const px4_msgs::msg::dds_::OffboardControlMode_& in, ControlModeFlags* out) {
  out->position = in.position();
  out->velocity = in.velocity();
  out->acceleration = in.acceleration();
  out->attitude = in.attitude();
  out->body_rate = in.body_rate();
  out->thrust_and_torque = in.thrust_and_torque();
  out->direct_actuator = in.direct_actuator();
}

void to_wire(const ControlModeFlags& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::OffboardControlMode_* out) {
  out->timestamp(timestamp_us);
  out->position(in.position);
  out->velocity(in.velocity);
  out->acceleration(in.acceleration);
  out->attitude(in.attitude);
  out->body_rate(in.body_rate);
  out->thrust_and_torque(in.thrust_and_torque);
  out->direct_actuator(in.direct_actuator);
}

void to_wire(const VehicleCommandOut& in, std::uint64_t timestamp_us, px4_msgs::msg::dds_::VehicleCommand_* out) {
  out->timestamp(timestamp_us);
  out->command(in.command);
  out->param1(in.param1);
  out->param2(in.param2);
  out->target_system(1);
  out->target_component(1);
  out->source_system(1);
  out->source_component(1);
  out->from_external(true);
}

}  // namespace px4
}  // namespace mppi
