// Helpers of the ground_sim tests: parameters as the core sets them, a
// mission, and a rig of diff_drive dynamics, a box world and the simulator.
#pragma once

#include <cmath>
#include <map>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/maps_test_util.hpp"
#include "ground_dynamics.hpp"
#include "ground_maps.hpp"
#include "ground_sim.hpp"
#include "mppi/mission.hpp"

namespace gsim_test {

using mppi::CommandOut;
using mppi::InitContext;
using mppi::MissionSpec;
using mppi::ParameterDeclarer;
using mppi::ParamValue;
using mppi::VoxelGrid;
using mppi::gsim::GroundSim;
using Params = std::map<std::string, ParamValue>;
using S = std::string;
using V = std::vector<double>;

template <class P>
inline bool configure(P* p, const Params& params, std::string* err) {
  ParameterDeclarer decl;
  p->declare_parameters(decl);
  for (const auto& s : decl.specs()) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = decl.find(k);
    if (!s) {
      *err = "no parameter " + k;
      return false;
    }
    if (!s->IsValid(v, err)) return false;
    s->assign(v);
  }
  return true;
}

inline MissionSpec mission(double gx, double gy, double timeout = 60.0) {
  MissionSpec m;
  m.goals.resize(1);
  m.goals[0].position = {gx, gy, 0.0};
  m.goal_tolerance = 0.2;
  m.timeout = timeout;
  return m;
}

// A box [3.5, 4.5] x [-1, 1] in a free world.
inline const char* kBox = "boxes:\n  - {center: [4, 0], size: [1, 2]}\n";

struct Rig {
  mppi::plugins::DiffDriveDynamics dyn;
  mppi::maps::GroundWorldSource world;
  VoxelGrid grid;
  MissionSpec m = mission(8.0, 0.0);
  GroundSim sim;
  std::uint64_t seed = 1;
  bool with_world = true;
  std::string out_dir;
  bool init(const Params& params, std::string* err) {
    if (!configure(&dyn, {}, err)) return false;
    InitContext dctx;
    dctx.instance = "dynamics";
    dctx.dt = 0.05;
    if (!dyn.init(dctx, err)) return false;
    InitContext ctx;
    ctx.instance = "transport";
    ctx.dynamics = &dyn;
    ctx.mission = &m;
    ctx.seed = seed;
    ctx.dt = 0.05;
    ctx.output_dir = out_dir;
    if (with_world) {
      const std::string path = maps_test::temp_path("sim_box.yaml");
      maps_test::write_file(path, kBox);
      if (!configure(&world, {{"source", S("file")}, {"file", path}}, err)) return false;
      InitContext wctx = ctx;
      wctx.instance = "world";
      if (!world.init(wctx, err)) return false;
      world.initialize(grid);
      ctx.world = &grid;
      ctx.geometry = world.geometry();
    }
    if (!configure(&sim, params, err)) return false;
    return sim.init(ctx, err);
  }
  /// The command (vx, wz) computed at time t, applied after the sim's delay.
  void command(double vx, double wz, double t, double computation = 0.0) {
    const float u[2] = {static_cast<float>(vx), static_cast<float>(wz)};
    CommandOut c;
    c.time = t;
    c.computation_time = computation;
    c.u = u;
    sim.send_command(c);
  }
  /// Lock-step: at every control step of dt send (vx, wz) and advance.
  void drive(double vx, double wz, double until, double dt = 0.05) {
    for (double t = sim.now(); t < until - 1e-9 && !sim.finished(nullptr); t += dt) {
      command(vx, wz, sim.now());
      sim.advance_to(sim.now() + dt);
    }
  }
  double metric(const std::string& key) const {
    for (const auto& mt : sim.metrics())
      if (mt.key == key) return mt.value;
    ADD_FAILURE() << "no metric " << key;
    return NAN;
  }
};


}  // namespace gsim_test
