// Plant (plant.hpp).
#include "plant.hpp"

#include <algorithm>
#include <cmath>

#include "mppi/philox.hpp"

namespace mppi {
namespace gsim {

namespace {
constexpr std::uint32_t kSlipTag = 0x534C4950u;  // "SLIP"
}

void normals2(std::uint64_t seed, std::uint64_t index, std::uint32_t tag, double* z0, double* z1) {
  std::uint32_t key[2];
  philox::make_key(seed, key);
  const std::uint32_t ctr[4] = {static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32), tag, 0u};
  std::uint32_t r[4];
  philox::philox4x32_10(ctr, key, r);
  float a, b;
  philox::box_muller(philox::uniform_from_bits(r[0]), philox::uniform_from_bits(r[1]), &a, &b);
  *z0 = a;
  *z1 = b;
}

void pose_rates(const ground::ModelParams& P, float th, const float* w, float* dx, float* dy, float* dth) {
  const float w2 = P.channels > 2 ? w[2] : 0.f;
  switch (P.model) {
    case ground::kOmni: ground::pose_rates<ground::kOmni>(P, th, w[0], w[1], w2, dx, dy, dth); break;
    case ground::kAckermann: ground::pose_rates<ground::kAckermann>(P, th, w[0], w[1], w2, dx, dy, dth); break;
    case ground::kWheels: ground::pose_rates<ground::kWheels>(P, th, w[0], w[1], w2, dx, dy, dth); break;
    default: ground::pose_rates<ground::kDiffDrive>(P, th, w[0], w[1], w2, dx, dy, dth); break;
  }
}

void Plant::configure(const ground::ModelParams& params, double tau, const SlipParams& slip, std::uint64_t seed) {
  P_ = params;
  P_.velocity_states = 1;
  P_.delay_flag = -1;
  P_.delay_steps = 0;
  tau_ = tau;
  slip_ = slip;
  seed_ = seed;
  cached_dt_ = -1.0;
}

void Plant::reset(double x, double y, double theta) {
  s_ = PlantState{};
  s_.x = x;
  s_.y = y;
  s_.theta = theta;
  steps_ = 0;
}

void Plant::step(double dt, const float* u_in) {
  if (dt != cached_dt_) {
    C_ = ground::make_step_constants(P_, static_cast<float>(dt), tau_);
    cached_dt_ = dt;
  }
  float u[ground::kMaxChannels] = {0.f, 0.f, 0.f};
  for (int j = 0; j < P_.channels; ++j) u[j] = u_in[j];
  ground::project(P_, u);
  float w[ground::kMaxChannels] = {0.f, 0.f, 0.f};
  for (int j = 0; j < P_.channels; ++j) w[j] = ground::reach(s_.v[j], u[j], C_.lag, C_.alpha, C_.up[j], C_.down[j]);
  float dx, dy, dth;
  pose_rates(P_, static_cast<float>(s_.theta), w, &dx, &dy, &dth);
  float sn, cs;
  ground::sincos(static_cast<float>(s_.theta), &sn, &cs);
  double ddx = dx, ddy = dy, ddth = dth;
  double vlong = static_cast<double>(cs) * dx + static_cast<double>(sn) * dy;
  double vlat = -static_cast<double>(sn) * dx + static_cast<double>(cs) * dy;
  if (slip_.any()) {
    double z0 = 0.0, z1 = 0.0;
    if (slip_.noise > 0.0 || slip_.lateral_noise > 0.0) normals2(seed_, steps_, kSlipTag, &z0, &z1);
    const double s = std::clamp(slip_.longitudinal + slip_.noise * z0, 0.0, 0.95);
    vlong *= 1.0 - s;
    ddth *= 1.0 - s;
    vlat += slip_.lateral * vlong * ddth + slip_.lateral_noise * z1;
    ddx = cs * vlong - sn * vlat;
    ddy = sn * vlong + cs * vlat;
  }
  s_.x += dt * ddx;
  s_.y += dt * ddy;
  s_.theta += dt * ddth;
  if (s_.theta > M_PI || s_.theta <= -M_PI) s_.theta = std::remainder(s_.theta, 2.0 * M_PI);
  for (int j = 0; j < P_.channels; ++j) s_.v[j] = w[j];
  s_.vx = vlong;
  s_.vy = vlat;
  s_.wz = ddth;
  ++steps_;
}

}  // namespace gsim
}  // namespace mppi
