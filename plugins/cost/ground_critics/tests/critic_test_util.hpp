// Helpers of the ground-critic tests: a tiny planar test model (states x, y,
// theta; controls vx, wz, or vx, vy, wz for the omni variant; optionally the
// velocities as states too), critics made with parameters the way the core
// makes them, and SoA batches of hand-set states and controls.
#pragma once

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ground_critics.hpp"
#include "mppi/dynamics.hpp"

namespace ground_test {

using Params = std::map<std::string, mppi::ParamValue>;

/// Planar kinematic test model. `omni`: controls vx, vy, wz; else vx, wz.
/// `velocity_states`: the state also holds the velocities (x, y, theta, vx,
/// [vy,] wz) and the controls are named ax, [ay,] aw; `heading` false drops theta.
class PlanarTestModel final : public mppi::Dynamics {
 public:
  /// `delay`: the state ends with a `delay_pending` element (a model with a command delay).
  explicit PlanarTestModel(bool omni = false, bool velocity_states = false, bool heading = true, bool delay = false) {
    state_.elements = {{"x", "m", "world"}, {"y", "m", "world"}};
    if (heading) state_.elements.push_back({"theta", "rad", "world yaw"});
    std::vector<std::string> vel = omni ? std::vector<std::string>{"vx", "vy", "wz"}
                                        : std::vector<std::string>{"vx", "wz"};
    if (velocity_states) {
      for (const auto& v : vel) state_.elements.push_back({v, "", "body"});
      for (const auto& v : vel) control_.elements.push_back({v == "wz" ? "aw" : "a" + v.substr(1), "", "body"});
    } else {
      for (const auto& v : vel) control_.elements.push_back({v, "", "body"});
    }
    if (delay) state_.elements.push_back({"delay_pending", "", "flag"});
  }
  const mppi::VectorSpec& state_spec() const override { return state_; }
  const mppi::VectorSpec& control_spec() const override { return control_; }
  /// Kinematic step for the models with velocity controls (x += R(theta) v dt,
  /// theta += wz dt); the others hold their state.
  void step(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u, float dt,
            const mppi::BatchView<float>& xn) const override {
    const bool kinematic = state_.size() == 3 && control_.elements[0].name == "vx";
    for (int i = 0; i < x.dim; ++i)
      for (int l = 0; l < x.lanes; ++l) xn(0, i, l) = x(0, i, l);
    if (!kinematic) return;
    const bool omni = control_.size() == 3;
    for (int l = 0; l < x.lanes; ++l) {
      const float th = x(0, 2, l), vx = u(0, 0, l), vy = omni ? u(0, 1, l) : 0.f, wz = u(0, omni ? 2 : 1, l);
      xn(0, 0, l) = x(0, 0, l) + (vx * std::cos(th) - vy * std::sin(th)) * dt;
      xn(0, 1, l) = x(0, 1, l) + (vx * std::sin(th) + vy * std::cos(th)) * dt;
      xn(0, 2, l) = th + wz * dt;
    }
  }
  /// Box limits of the controls (default: none).
  void set_bounds(std::vector<float> lo, std::vector<float> hi) {
    lo_ = std::move(lo);
    hi_ = std::move(hi);
  }
  void control_bounds(float* lo, float* hi) const override {
    for (int j = 0; j < control_.size(); ++j) {
      lo[j] = lo_.empty() ? -1e30f : lo_[static_cast<std::size_t>(j)];
      hi[j] = hi_.empty() ? 1e30f : hi_[static_cast<std::size_t>(j)];
    }
  }

 private:
  mppi::VectorSpec state_, control_;
  std::vector<float> lo_, hi_;
};

/// Creates critic C, assigns every parameter's default, then `params`, and
/// initialises it against `ctx`. Null with *error on a failure.
template <class C>
std::unique_ptr<C> make_critic(const Params& params, mppi::InitContext ctx, std::string* error) {
  auto c = std::make_unique<C>();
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
  ctx.instance = "costs.test";
  if (!c->init(ctx, error)) return nullptr;
  return c;
}

/// A block of `lanes` rollouts of T steps: states x_1..x_T and controls
/// u_0..u_{T-1}, SoA with stride = lanes.
struct Batch {
  int T, nx, nu, lanes;
  std::vector<float> x, u;
  Batch(int T_, int nx_, int nu_, int lanes_)
      : T(T_), nx(nx_), nu(nu_), lanes(lanes_),
        x(static_cast<std::size_t>(T_) * nx_ * lanes_, 0.f), u(static_cast<std::size_t>(T_) * nu_ * lanes_, 0.f) {}
  float& X(int t, int i, int l) { return x[(static_cast<std::size_t>(t) * nx + i) * lanes + l]; }
  float& U(int t, int j, int l) { return u[(static_cast<std::size_t>(t) * nu + j) * lanes + l]; }
  mppi::BatchView<const float> xv() const { return {x.data(), T, nx, lanes, lanes}; }
  mppi::BatchView<const float> uv() const { return {u.data(), T, nu, lanes, lanes}; }
  /// Every step of lane l: pose (px, py, yaw) at x[0..2].
  void pose(int t, int l, float px, float py, float yaw) {
    X(t, 0, l) = px;
    X(t, 1, l) = py;
    X(t, 2, l) = yaw;
  }
};

/// Per-step costs (t * lanes + l) of a critic on a batch.
inline std::vector<float> step_costs(const mppi::Cost& c, const Batch& b) {
  std::vector<float> out(static_cast<std::size_t>(b.T) * b.lanes, -1.f);
  c.running_cost(b.xv(), b.uv(), out.data(), b.lanes);
  return out;
}

/// The sum over the horizon per lane.
inline std::vector<double> lane_sums(const mppi::Cost& c, const Batch& b) {
  const std::vector<float> s = step_costs(c, b);
  std::vector<double> r(static_cast<std::size_t>(b.lanes), 0.0);
  for (int t = 0; t < b.T; ++t)
    for (int l = 0; l < b.lanes; ++l) r[static_cast<std::size_t>(l)] += s[static_cast<std::size_t>(t) * b.lanes + l];
  return r;
}

/// A path of poses spaced `ds` along the polyline through `corners` (headings along it).
inline std::vector<mppi::Pose> polyline(const std::vector<std::array<double, 2>>& corners, double ds) {
  std::vector<mppi::Pose> p;
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    const double dx = corners[c + 1][0] - corners[c][0], dy = corners[c + 1][1] - corners[c][1];
    const double len = std::sqrt(dx * dx + dy * dy), yaw = std::atan2(dy, dx);
    const int n = static_cast<int>(std::lround(len / ds));
    for (int i = (c == 0 ? 0 : 1); i <= n; ++i)
      p.push_back(mppi::Pose::from_yaw({corners[c][0] + dx * i / n, corners[c][1] + dy * i / n, 0.0}, yaw));
  }
  return p;
}

}  // namespace ground_test
