// setpoints.cpp - see mppi/px4/setpoints.hpp.
#include "mppi/px4/setpoints.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace mppi {
namespace px4 {

bool probe_limits(const Dynamics& dyn, VehicleLimits* out, std::string* why) {
  const int nu = dyn.nu();
  std::vector<float> u0(nu, 0.f);
  dyn.nominal_control(u0.data());
  WrenchData w0;
  ActuatorsData a0;
  std::string e;
  if (!dyn.command_to_wrench(u0.data(), &w0, &e)) {
    *why = "the dynamics gives no body wrench for its nominal control (" + e + ")";
    return false;
  }
  if (!dyn.command_to_actuators(u0.data(), &a0, &e)) {
    *why = "the dynamics gives no rotor speeds for its nominal control (" + e + ")";
    return false;
  }
  const int n = static_cast<int>(a0.velocity.size());
  if (n < 1 || n > 12 || a0.normalized.size() != a0.velocity.size() || !(a0.normalized[0] > 0)) {
    *why = "the dynamics' rotor speeds for its nominal control are not 1..12 positive speeds with normalised values";
    return false;
  }
  const double wmax = a0.velocity[0] / a0.normalized[0];
  // Jacobians of rotor thrust (w^2) and wrench with respect to the control.
  Eigen::MatrixXd ds(n, nu), dw(6, nu);
  auto wrench_vec = [](const WrenchData& w) {
    Eigen::VectorXd v(6);
    v << w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2];
    return v;
  };
  Eigen::VectorXd s0(n);
  for (int i = 0; i < n; ++i) s0[i] = a0.velocity[i] * a0.velocity[i];
  const Eigen::VectorXd wv0 = wrench_vec(w0);
  for (int j = 0; j < nu; ++j) {
    std::vector<float> up = u0;
    const double h = 1e-3 * std::max(1.0, std::fabs(double(up[j])));
    up[j] = static_cast<float>(up[j] + h);
    const double hh = double(up[j]) - double(u0[j]);
    WrenchData w;
    ActuatorsData a;
    if (!dyn.command_to_wrench(up.data(), &w, &e) || !dyn.command_to_actuators(up.data(), &a, &e) ||
        static_cast<int>(a.velocity.size()) != n) {
      *why = "the dynamics' command conversions fail near its nominal control (" + e + ")";
      return false;
    }
    for (int i = 0; i < n; ++i) ds(i, j) = (a.velocity[i] * a.velocity[i] - s0[i]) / hh;
    dw.col(j) = (wrench_vec(w) - wv0) / hh;
  }
  // Wrench per unit rotor thrust (w^2): M = dW/du (dS/du)^+.
  const Eigen::MatrixXd m = dw * ds.completeOrthogonalDecomposition().pseudoInverse();
  auto best = [&](int row) {
    double s = 0.0;
    for (int i = 0; i < n; ++i) s += std::max(0.0, m(row, i));
    return s * wmax * wmax;
  };
  out->hover_thrust = w0.force[2];
  out->max_thrust = best(2);
  out->max_torque = {best(3), best(4), best(5)};
  out->max_rotor_speed = wmax;
  out->rotors = n;
  if (!(out->max_thrust > out->hover_thrust) || !(out->max_torque[0] > 0) || !(out->max_torque[1] > 0) ||
      !(out->max_torque[2] > 0)) {
    *why = "the dynamics' rotors cannot lift the nominal control's thrust or give torque about every axis";
    return false;
  }
  return true;
}

namespace {
float clamp1(double v) { return static_cast<float>(std::max(-1.0, std::min(1.0, v))); }
}  // namespace

void normalise_wrench(const WrenchData& w, const VehicleLimits& lim, std::array<float, 3>* thrust_frd,
                      std::array<float, 3>* torque_frd) {
  const Vec3 f = flu_to_frd(w.force), t = flu_to_frd(w.torque);
  for (int i = 0; i < 3; ++i) {
    (*thrust_frd)[i] = clamp1(f[i] / lim.max_thrust);
    (*torque_frd)[i] = clamp1(t[i] / lim.max_torque[i]);
  }
}

WrenchData denormalise_wrench(const std::array<float, 3>& thrust_frd, const std::array<float, 3>& torque_frd,
                              const VehicleLimits& lim) {
  WrenchData w;
  Vec3 f, t;
  for (int i = 0; i < 3; ++i) {
    f[i] = double(thrust_frd[i]) * lim.max_thrust;
    t[i] = double(torque_frd[i]) * lim.max_torque[i];
  }
  w.force = frd_to_flu(f);
  w.torque = frd_to_flu(t);
  return w;
}

void motors_from_rotor_speeds(const std::vector<double>& w, const VehicleLimits& lim, std::array<float, 12>* control) {
  control->fill(std::numeric_limits<float>::quiet_NaN());
  for (std::size_t i = 0; i < w.size() && i < control->size(); ++i) {
    const double f = w[i] / lim.max_rotor_speed;
    (*control)[i] = static_cast<float>(std::max(0.0, std::min(1.0, f * f)));
  }
}

std::vector<double> rotor_speeds_from_motors(const std::array<float, 12>& control, const VehicleLimits& lim) {
  std::vector<double> w(static_cast<std::size_t>(std::max(0, std::min(lim.rotors, 12))), 0.0);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double c = control[i];
    const double f = c > 0 ? std::min(1.0, c) : 0.0;  // NaN -> 0
    w[i] = std::sqrt(f) * lim.max_rotor_speed;
  }
  return w;
}

}  // namespace px4
}  // namespace mppi
