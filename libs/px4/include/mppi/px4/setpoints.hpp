// mppi/px4/setpoints.hpp - the vehicle's limits and PX4's normalised
// setpoints.
//
// PX4 takes thrust and torque normalised to [-1, 1] in body FRD
// (VehicleThrustSetpoint, VehicleTorqueSetpoint), body rates [rad/s, FRD] plus
// normalised thrust (VehicleRatesSetpoint.thrust_body), or normalised motor
// commands (ActuatorMotors.control, 0..1 = no to full thrust of that motor).
// Here: normalised = physical / the vehicle's maximum, with
//   max_thrust    = the collective thrust with every rotor at full speed,
//   max_torque[i] = the largest torque about body axis i the rotors can give,
// and motor command = rotor thrust fraction (w / w_max)^2.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/px4/frames.hpp"

namespace mppi {
namespace px4 {

/// What a dynamics' command conversions say about the vehicle.
struct VehicleLimits {
  double hover_thrust = 0.0;       ///< [N] the nominal control's thrust
  double max_thrust = 0.0;         ///< [N]
  Vec3 max_torque{0, 0, 0};        ///< [N m] about body x, y, z
  double max_rotor_speed = 0.0;    ///< [rad/s]
  int rotors = 0;
};

/// Derives the limits from the dynamics' command_to_wrench and
/// command_to_actuators around its nominal control: the rotor thrusts
/// (speed^2) and the wrench are linear in the control there, so the wrench
/// per rotor thrust follows, and full-speed rotors give the maxima. False and
/// one line in *why when the dynamics lacks either conversion or gives no
/// rotor speeds.
bool probe_limits(const Dynamics& dyn, VehicleLimits* out, std::string* why);

/// Body wrench (FLU, N and N m) -> normalised FRD thrust and torque, each
/// component clamped to [-1, 1].
void normalise_wrench(const WrenchData& w, const VehicleLimits& lim, std::array<float, 3>* thrust_frd,
                      std::array<float, 3>* torque_frd);
/// The inverse: normalised FRD thrust and torque -> body wrench (FLU).
WrenchData denormalise_wrench(const std::array<float, 3>& thrust_frd, const std::array<float, 3>& torque_frd,
                              const VehicleLimits& lim);
/// Rotor speeds [rad/s] -> ActuatorMotors.control (thrust fractions, 0..1;
/// the unused entries NaN, PX4's "disarmed").
void motors_from_rotor_speeds(const std::vector<double>& w, const VehicleLimits& lim, std::array<float, 12>* control);
/// The inverse (NaN or negative -> 0; above 1 -> full speed).
std::vector<double> rotor_speeds_from_motors(const std::array<float, 12>& control, const VehicleLimits& lim);

}  // namespace px4
}  // namespace mppi
