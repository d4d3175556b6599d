// Helpers of the obstacles tests: a planar test model (states x, y, theta;
// controls vx, wz), the cost made with parameters the way the core makes
// them, SoA batches of hand-set poses, one-layer occupancy maps.
#pragma once

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/voxel_grid.hpp"
#include "obstacles.hpp"

namespace obstacles_test {

using Params = std::map<std::string, mppi::ParamValue>;

class PlanarModel final : public mppi::Dynamics {
 public:
  PlanarModel() {
    state_.elements = {{"x", "m", "world"}, {"y", "m", "world"}, {"theta", "rad", "world yaw"}};
    control_.elements = {{"vx", "m/s", "body"}, {"wz", "rad/s", "body"}};
  }
  const mppi::VectorSpec& state_spec() const override { return state_; }
  const mppi::VectorSpec& control_spec() const override { return control_; }
  void step(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>&, float,
            const mppi::BatchView<float>& xn) const override {
    for (int i = 0; i < x.dim; ++i)
      for (int l = 0; l < x.lanes; ++l) xn(0, i, l) = x(0, i, l);
  }

 private:
  mppi::VectorSpec state_, control_;
};

/// The cost with every default, then `params`, initialised against `ctx`. Null with *error on failure.
inline std::unique_ptr<mppi::plugins::ObstaclesCost> make_cost(const Params& params, mppi::InitContext ctx,
                                                               std::string* error) {
  auto c = std::make_unique<mppi::plugins::ObstaclesCost>();
  mppi::ParameterDeclarer d;
  c->declare_parameters(d);
  for (const auto& s : d.specs())
    if (!s->required) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = d.find(k);
    if (!s) {
      *error = "no parameter '" + k + "'";
      return nullptr;
    }
    std::string why;
    if (!s->IsValid(v, &why)) {
      *error = k + ": " + why;
      return nullptr;
    }
    s->assign(v);
  }
  ctx.instance = "costs.obstacles";
  if (!c->init(ctx, error)) return nullptr;
  return c;
}

/// A one-layer grid of nx x ny free cells of `res` at the origin.
inline mppi::VoxelGrid flat_map(int nx, int ny, double res) {
  mppi::GridGeometry g;
  g.size = {nx, ny, 1};
  g.resolution = {res, res, 1.0};
  g.origin = {0.0, 0.0, 0.0};
  return mppi::VoxelGrid(g, mppi::Cell::kFree);
}

/// `lanes` rollouts of T poses, SoA with stride = lanes.
struct Batch {
  int T, lanes;
  std::vector<float> x, u;
  Batch(int T_, int lanes_)
      : T(T_),
        lanes(lanes_),
        x(static_cast<std::size_t>(T_) * 3 * lanes_, 0.f),
        u(static_cast<std::size_t>(T_) * 2 * lanes_, 0.f) {}
  float& X(int t, int i, int l) { return x[(static_cast<std::size_t>(t) * 3 + i) * lanes + l]; }
  mppi::BatchView<const float> xv() const { return {x.data(), T, 3, lanes, lanes}; }
  mppi::BatchView<const float> uv() const { return {u.data(), T, 2, lanes, lanes}; }
  void pose(int t, int l, float px, float py, float yaw) {
    X(t, 0, l) = px;
    X(t, 1, l) = py;
    X(t, 2, l) = yaw;
  }
  void lane(int l, float px, float py, float yaw) {
    for (int t = 0; t < T; ++t) pose(t, l, px, py, yaw);
  }
};

inline std::vector<float> step_costs(const mppi::Cost& c, const Batch& b) {
  std::vector<float> out(static_cast<std::size_t>(b.T) * b.lanes, -1.f);
  c.running_cost(b.xv(), b.uv(), out.data(), b.lanes);
  return out;
}

inline std::vector<double> lane_sums(const mppi::Cost& c, const Batch& b) {
  const std::vector<float> s = step_costs(c, b);
  std::vector<double> r(static_cast<std::size_t>(b.lanes), 0.0);
  for (int t = 0; t < b.T; ++t)
    for (int l = 0; l < b.lanes; ++l) r[static_cast<std::size_t>(l)] += s[static_cast<std::size_t>(t) * b.lanes + l];
  return r;
}

}  // namespace obstacles_test
