// Shared fixtures of the simulator tests: a minimal quadrotor model (the
// conversions the simulator uses), a one-pole world and a configured simulator.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "mppi/dynamics.hpp"
#include "mppi/mission.hpp"
#include "mppi/quadrotor/model.hpp"
#include "mppi/voxel_grid.hpp"
#include "simulator.hpp"

namespace simtest {

using mppi::quad::Params;
namespace quad = mppi::quad;

/// Minimal quadrotor prediction model: the conversions the simulator uses.
class TestQuad : public mppi::Dynamics {
 public:
  TestQuad() {
    const char* xn[] = {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"};
    for (const char* n : xn) xs_.elements.push_back({n, "", ""});
    const char* un[] = {"F", "tau_x", "tau_y", "tau_z"};
    for (const char* n : un) us_.elements.push_back({n, "", ""});
  }
  const mppi::VectorSpec& state_spec() const override { return xs_; }
  const mppi::VectorSpec& control_spec() const override { return us_; }
  void step(const mppi::BatchView<const float>&, const mppi::BatchView<const float>&, float,
            const mppi::BatchView<float>&) const override {}
  void nominal_control(float* u) const override {
    u[0] = static_cast<float>(P.mass * P.gravity);
    u[1] = u[2] = u[3] = 0.f;
  }
  bool state_from_odometry(const mppi::OdometryData& o, float* x, std::string* err) const override {
    for (double v : o.position) if (!std::isfinite(v)) { *err = "nan"; return false; }
    double R[9];
    quad::rotation_from_quaternion(o.orientation.data(), R);
    double phi, th, psi;
    quad::euler_zxy_from_rotation(R, &phi, &th, &psi);
    const auto& vb = o.linear_velocity;
    for (int i = 0; i < 3; ++i) {
      x[i] = static_cast<float>(o.position[i]);
      x[6 + i] = static_cast<float>(R[3 * i] * vb[0] + R[3 * i + 1] * vb[1] + R[3 * i + 2] * vb[2]);
      x[9 + i] = static_cast<float>(o.angular_velocity[i]);
    }
    x[3] = static_cast<float>(phi); x[4] = static_cast<float>(th); x[5] = static_cast<float>(psi);
    return true;
  }
  bool command_to_actuators(const float* u, mppi::ActuatorsData* out, std::string* err) const override {
    double ud[4] = {u[0], u[1], u[2], u[3]};
    for (double v : ud) if (!std::isfinite(v)) { *err = "nan"; return false; }
    double w[4];
    quad::rotor_speeds_from_wrench(P, ud, w);
    out->velocity.assign(w, w + 4);
    return true;
  }
  Params<double> P;
 private:
  mppi::VectorSpec xs_, us_;
};

/// One vertical cylinder at (cx, cy), radius r, from the ground to 8 m, and the ground z = 0.
class OnePole : public mppi::WorldGeometry {
 public:
  double cx = 5, cy = 0, r = 0.16;
  double distance(const double* p) const override {
    const double dh = std::hypot(p[0] - cx, p[1] - cy) - r;
    double dc = dh;
    if (p[2] > 8.0) dc = std::hypot(std::max(dh, 0.0), p[2] - 8.0);
    return std::min(dc, p[2]);
  }
  std::array<double, 6> bounds() const override { return {0, -5, 0, 10, 5, 8}; }
};

struct Rig {
  TestQuad dyn;
  OnePole pole;
  mppi::MissionSpec mission;
  bool land = false;  ///< the reference provider's landing leg after the last goal
  mppi::ParameterDeclarer decl;
  mppi::sim::Simulator sim;
  std::string out_dir;
  mppi::Reference initial_ref;
  /// What the goal_sequence reference provider tells plugins at init (its extension values).
  void reference_context(mppi::InitContext* ctx) {
    ctx->reference_extensions = {"landing", "land_at_end", "landing_height", "landed_tolerance", "landed_speed"};
    initial_ref.extension = {0.f, land ? 1.f : 0.f, 0.f, 0.15f, 0.3f};
    ctx->reference = &initial_ref;
  }
  Rig() {
    mission.start_position = {0, 0, 1.5};
    mission.goals = {{20, 0, 1.5}};
    sim.declare_parameters(decl);
  }
  template <class T> void set(const std::string& name, T v) {
    const mppi::ParamSpec* s = decl.find(name);
    ASSERT_NE(s, nullptr) << name;
    s->assign(mppi::ParamValue(v));
  }
  void quiet() {  // deterministic, ideal world
    set("wind", false);
    set("noise", false);
    set("estimator", std::string("truth"));
    set("mass_factor", 1.0);
    set("inertia_factor", 1.0);
  }
  void init(std::uint64_t seed = 7) {
    mppi::InitContext ctx;
    ctx.instance = "transport";
    ctx.dynamics = &dyn;
    ctx.geometry = &pole;
    ctx.mission = &mission;
    reference_context(&ctx);
    ctx.seed = seed;
    ctx.output_dir = out_dir;
    std::string err;
    ASSERT_TRUE(sim.init(ctx, &err)) << err;
  }
  /// One control cycle at 50 Hz with command u.
  void cycle(double t, const float* u, double comp = 0.0) {
    sim.advance_to(t);
    auto s = sim.latest_state();
    mppi::CommandOut c;
    c.time = s.time;
    c.computation_time = comp;
    c.u = u;
    sim.send_command(c);
    mppi::IterationReport r;
    r.time = s.time;
    r.min_cost = 42.0;
    r.iteration_ms = 1.5;
    sim.report(r);
  }
};

}  // namespace simtest
