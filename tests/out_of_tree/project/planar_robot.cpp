// A planar robot written outside the mppi source tree: a kinematic unicycle
// (state x, y, heading; controls v, omega) and a cost that drives it to the
// reference's goal pose (position and heading).
#include <algorithm>
#include <cmath>

#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"

namespace oot {

class PlanarRobot final : public mppi::Dynamics {
 public:
  PlanarRobot() {
    state_.elements = {{"x", "m", "world"}, {"y", "m", "world"}, {"heading", "rad", "world yaw"}};
    control_.elements = {{"v", "m/s", "body"}, {"omega", "rad/s", "body"}};
  }
  const mppi::VectorSpec& state_spec() const override { return state_; }
  const mppi::VectorSpec& control_spec() const override { return control_; }
  void step(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u, float dt,
            const mppi::BatchView<float>& xn) const override {
    const float *px = x.at(0, 0), *py = x.at(0, 1), *ph = x.at(0, 2), *v = u.at(0, 0), *w = u.at(0, 1);
    float *nx = xn.at(0, 0), *ny = xn.at(0, 1), *nh = xn.at(0, 2);
    for (int l = 0; l < x.lanes; ++l) {
      nx[l] = px[l] + v[l] * std::cos(ph[l]) * dt;
      ny[l] = py[l] + v[l] * std::sin(ph[l]) * dt;
      nh[l] = ph[l] + w[l] * dt;
    }
  }
  void control_bounds(float* lo, float* hi) const override {
    lo[0] = -max_speed_; hi[0] = max_speed_;
    lo[1] = -max_turn_; hi[1] = max_turn_;
  }
  void normalize_state(float* x) const override { x[2] = std::remainder(x[2], 6.2831853f); }
  bool state_from_odometry(const mppi::OdometryData& o, float* x, std::string*) const override {
    x[0] = static_cast<float>(o.position[0]);
    x[1] = static_cast<float>(o.position[1]);
    const auto& q = o.orientation;
    x[2] = static_cast<float>(std::atan2(2.0 * (q[3] * q[2] + q[0] * q[1]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])));
    return true;
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("max_speed", &max_speed_, 1.0f).positive().unit("m/s").describe("|v| limit");
    p.add("max_turn_rate", &max_turn_, 1.5f).positive().unit("rad/s").describe("|omega| limit");
  }

 private:
  mppi::VectorSpec state_, control_;
  float max_speed_ = 1.0f, max_turn_ = 1.5f;
};

class GoalPoseCost final : public mppi::Cost {
 public:
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u,
                    float* out, int stride) const override {
    (void)u;
    const mppi::Reference& r = reference();
    const float gx = static_cast<float>(r.goal.position[0]), gy = static_cast<float>(r.goal.position[1]);
    const float gh = static_cast<float>(r.goal.yaw());
    for (int t = 0; t < x.steps; ++t) {
      const float *px = x.at(t, 0), *py = x.at(t, 1), *ph = x.at(t, 2);
      float* o = out + t * stride;
      for (int l = 0; l < x.lanes; ++l) {
        const float dx = px[l] - gx, dy = py[l] - gy;
        const float d2 = dx * dx + dy * dy;
        // the heading counts near the goal, where the position is nearly reached
        const float near = 1.0f / (1.0f + d2 / (blend_ * blend_));
        const float dh = std::remainder(ph[l] - gh, 6.2831853f);
        o[l] = position_weight_ * d2 + heading_weight_ * near * dh * dh;
      }
    }
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("position_weight", &position_weight_, 1.0f).at_least(0.0).unit("1/m^2").describe("weight of |p - g|^2");
    p.add("heading_weight", &heading_weight_, 2.0f).at_least(0.0).unit("1/rad^2")
        .describe("weight of the heading error near the goal");
    p.add("blend_distance", &blend_, 0.5f).positive().unit("m").describe("the heading term fades in within this");
  }

 private:
  float position_weight_ = 1.0f, heading_weight_ = 2.0f, blend_ = 0.5f;
};

}  // namespace oot

MPPI_EXPORT_PLUGIN(oot::PlanarRobot, kDynamics, oot_planar_robot, "0.1.0",
                   "out-of-tree planar robot: x, y, heading; controls v, omega");
MPPI_EXPORT_PLUGIN(oot::GoalPoseCost, kCost, oot_goal_pose, "0.1.0",
                   "out-of-tree cost: squared distance to the goal and heading error near it");
