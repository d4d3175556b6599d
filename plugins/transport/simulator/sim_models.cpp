// Simulator building blocks; see sim_models.hpp.
#include "sim_models.hpp"

#include <algorithm>

namespace mppi {
namespace sim {

namespace {
std::uint64_t splitmix64(std::uint64_t* s) {
  std::uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
inline std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

// ---- Rng --------------------------------------------------------------------

void Rng::reseed(std::uint64_t seed) {
  std::uint64_t s = seed;
  for (auto& v : s_) v = splitmix64(&s);
  has_spare_ = false;
}

std::uint64_t Rng::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  const double u2 = uniform();
  const double rho = std::sqrt(-2.0 * std::log(u1));
  spare_ = rho * std::sin(kTwoPi * u2);
  has_spare_ = true;
  return rho * std::cos(kTwoPi * u2);
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t tag) {
  std::uint64_t s = seed ^ (tag * 0xd1b54a32d192ed03ULL);
  splitmix64(&s);
  return splitmix64(&s);
}

// ---- Wind -------------------------------------------------------------------

bool Wind::gust_active(double t) const {
  if (!(p_.gust_period > 0.0) || !(p_.gust_duration > 0.0)) return false;
  const double phase = std::fmod(t, p_.gust_period);
  return phase >= p_.gust_period - p_.gust_duration;
}

namespace {
// A force of magnitude N(|mean|, variance) along the mean's direction.
void add_random_along(const std::array<double, 3>& mean, double variance, Rng* rng, double* f) {
  const double n = std::sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]);
  if (!(n > 0.0)) return;
  const double mag = n + std::sqrt(std::max(variance, 0.0)) * rng->normal();
  for (int i = 0; i < 3; ++i) f[i] += mean[i] / n * mag;
}
}  // namespace

void Wind::sample(double t, double* f) {
  f[0] = f[1] = f[2] = 0.0;
  if (!p_.enabled) return;
  add_random_along(p_.mean, p_.variance, &rng_, f);
  if (gust_active(t)) add_random_along(p_.gust_mean, p_.gust_variance, &rng_, f);
}

// ---- rotations --------------------------------------------------------------

void mat_mul(const double* A, const double* B, double* C) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

void rot_from_euler_zxy(double phi, double theta, double psi, double* R) {
  quad::rotation_zxy(phi, theta, psi, R);
}

void rot_exp(const double* e, double* R) {
  const double th2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  const double th = std::sqrt(th2);
  double a, b;  // R = I + a [e]x + b [e]x^2
  if (th < 1e-6) {
    a = 1.0 - th2 / 6.0;
    b = 0.5 - th2 / 24.0;
  } else {
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
  }
  const double x = e[0], y = e[1], z = e[2];
  // [e]x = [[0,-z,y],[z,0,-x],[-y,x,0]]; [e]x^2 = e e^T - th2 I
  R[0] = 1 + b * (x * x - th2); R[1] = -a * z + b * x * y;     R[2] = a * y + b * x * z;
  R[3] = a * z + b * x * y;     R[4] = 1 + b * (y * y - th2);  R[5] = -a * x + b * y * z;
  R[6] = -a * y + b * x * z;    R[7] = a * x + b * y * z;      R[8] = 1 + b * (z * z - th2);
}

namespace {
void orthonormalize(double* R) {
  // Gram-Schmidt on the columns c0, c1; c2 = c0 x c1.
  double c0[3] = {R[0], R[3], R[6]}, c1[3] = {R[1], R[4], R[7]};
  double n0 = std::sqrt(c0[0] * c0[0] + c0[1] * c0[1] + c0[2] * c0[2]);
  for (double& v : c0) v /= n0;
  const double d = c0[0] * c1[0] + c0[1] * c1[1] + c0[2] * c1[2];
  for (int i = 0; i < 3; ++i) c1[i] -= d * c0[i];
  double n1 = std::sqrt(c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2]);
  for (double& v : c1) v /= n1;
  const double c2[3] = {c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2],
                        c0[0] * c1[1] - c0[1] * c1[0]};
  for (int r = 0; r < 3; ++r) {
    R[3 * r] = c0[r];
    R[3 * r + 1] = c1[r];
    R[3 * r + 2] = c2[r];
  }
}
}  // namespace

void rot_integrate(double* R, const double* w, double dt) {
  const double e[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
  double E[9], out[9];
  rot_exp(e, E);
  mat_mul(R, E, out);
  orthonormalize(out);
  std::copy(out, out + 9, R);
}

void rot_error(const double* Ra, const double* Rb, double* e) {
  double E[9];
  for (int r = 0; r < 3; ++r)  // E = Ra^T Rb
    for (int c = 0; c < 3; ++c)
      E[3 * r + c] = Ra[r] * Rb[c] + Ra[3 + r] * Rb[3 + c] + Ra[6 + r] * Rb[6 + c];
  const double v[3] = {0.5 * (E[7] - E[5]), 0.5 * (E[2] - E[6]), 0.5 * (E[3] - E[1])};
  const double s = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);  // sin(angle)
  const double c = 0.5 * (E[0] + E[4] + E[8] - 1.0);                    // cos(angle)
  const double angle = std::atan2(s, c);
  const double k = s > 1e-9 ? angle / s : 1.0;
  for (int i = 0; i < 3; ++i) e[i] = k * v[i];
}

// ---- Plant ------------------------------------------------------------------

double Plant::lag(double w, double w_cmd, double dt) const {
  const auto& b = p_.body;
  w_cmd = std::min(std::max(w_cmd, b.min_rotor_speed), b.max_rotor_speed);
  const double tau = w_cmd > w ? p_.tau_up : p_.tau_down;
  const double a = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
  w += (w_cmd - w) * a;
  return std::min(std::max(w, b.min_rotor_speed), b.max_rotor_speed);
}

void Plant::reset_hover(const double* p, double yaw) {
  x_.fill(0.0);
  x_[quad::kX] = p[0];
  x_[quad::kY] = p[1];
  x_[quad::kZ] = std::max(p[2], p_.ground_height + p_.rest_height);
  x_[quad::kPsi] = quad::wrap_angle(yaw);
  w_.fill(p_.body.hover_rotor_speed());
  on_ground_ = x_[quad::kZ] <= p_.ground_height + p_.rest_height;
  touchdown_vz_ = 0.0;
  f_body_ = {0.0, 0.0, p_.body.gravity};
}

void Plant::step(double dt, const double* w_cmd, const double* ext_force) {
  const auto& b = p_.body;
  for (int i = 0; i < 4; ++i) w_[i] = lag(w_[i], w_cmd[i], dt);
  double s[4], u[4];
  for (int i = 0; i < 4; ++i) s[i] = w_[i] * w_[i];
  quad::wrench_from_rotor_sq(b, s, u);

  double R[9];
  quad::rotation_zxy(x_[quad::kPhi], x_[quad::kTheta], x_[quad::kPsi], R);
  // Rotor drag: -sum|w_i| c v_perp, v_perp = v - (v . z_B) z_B (still air).
  const double zb[3] = {R[2], R[5], R[8]};
  const double* v = x_.data() + quad::kVx;
  const double vz = v[0] * zb[0] + v[1] * zb[1] + v[2] * zb[2];
  const double wsum = std::fabs(w_[0]) + std::fabs(w_[1]) + std::fabs(w_[2]) + std::fabs(w_[3]);
  double f_ext[3];
  for (int i = 0; i < 3; ++i) {
    const double vp = v[i] - vz * zb[i];
    f_ext[i] = -wsum * p_.rotor_drag * vp + (ext_force ? ext_force[i] : 0.0);
  }
  double xn[quad::kStateDim];
  quad::rk4_step(b, x_.data(), u, dt, xn, f_ext);
  xn[quad::kPsi] = quad::wrap_angle(xn[quad::kPsi]);
  std::copy(xn, xn + quad::kStateDim, x_.begin());

  // Ground: a plane the vehicle rests on; touching it stops the descent.
  const double zmin = p_.ground_height + p_.rest_height;
  double fw[3];
  if (x_[quad::kZ] <= zmin && x_[quad::kVz] <= 0.0) {
    if (!on_ground_) touchdown_vz_ = x_[quad::kVz];
    on_ground_ = true;
    x_[quad::kZ] = zmin;
    x_[quad::kVx] = x_[quad::kVy] = x_[quad::kVz] = 0.0;
    x_[quad::kPhi] = x_[quad::kTheta] = 0.0;
    x_[quad::kP] = x_[quad::kQ] = x_[quad::kR] = 0.0;
    fw[0] = 0.0; fw[1] = 0.0; fw[2] = b.gravity;  // the ground holds the weight
  } else {
    on_ground_ = false;
    for (int i = 0; i < 3; ++i) fw[i] = (R[3 * i + 2] * u[quad::kF] + f_ext[i]) / b.mass;
  }
  // accelerometer: specific force in the body frame (R^T f)
  quad::rotation_zxy(x_[quad::kPhi], x_[quad::kTheta], x_[quad::kPsi], R);
  for (int c = 0; c < 3; ++c) f_body_[c] = R[c] * fw[0] + R[3 + c] * fw[1] + R[6 + c] * fw[2];
}

// ---- Estimator --------------------------------------------------------------

void Estimator::configure(const SensorParams& s, const EstimatorParams& e, std::uint64_t seed) {
  s_ = s;
  e_ = e;
  rng_.reseed(seed);
}

void Estimator::reset(const double* x) {
  est_.position = {x[quad::kX], x[quad::kY], x[quad::kZ]};
  est_.velocity = {x[quad::kVx], x[quad::kVy], x[quad::kVz]};
  est_.rates = {x[quad::kP], x[quad::kQ], x[quad::kR]};
  rot_from_euler_zxy(x[quad::kPhi], x[quad::kTheta], x[quad::kPsi], est_.R.data());
  gyro_bias_.fill(0.0);
  accel_bias_.fill(0.0);
  bias_est_.fill(0.0);
  next_gps_ = next_att_ = 0.0;
  const double sp = s_.noise ? s_.gps_position_noise : 0.01;
  const double sv = s_.noise ? s_.gps_velocity_noise : 0.01;
  for (auto& P : P_) P = {sp * sp, 0.0, sv * sv};
}

void Estimator::kf_predict(double dt, const double* a) {
  const double q = e_.accel_process_noise * e_.accel_process_noise;
  for (int i = 0; i < 3; ++i) {
    est_.position[i] += est_.velocity[i] * dt + 0.5 * a[i] * dt * dt;
    est_.velocity[i] += a[i] * dt;
    auto& P = P_[i];
    const double pp = P[0] + 2.0 * dt * P[1] + dt * dt * P[2] + q * dt * dt * dt / 3.0;
    const double pv = P[1] + dt * P[2] + q * dt * dt / 2.0;
    const double vv = P[2] + q * dt;
    P = {pp, pv, vv};
  }
}

void Estimator::kf_update(int i, int which, double z, double var) {
  auto& P = P_[i];
  var = std::max(var, 1e-8);
  if (which == 0) {  // position
    const double S = P[0] + var;
    const double k0 = P[0] / S, k1 = P[1] / S;
    const double y = z - est_.position[i];
    est_.position[i] += k0 * y;
    est_.velocity[i] += k1 * y;
    P = {P[0] - P[0] * P[0] / S, P[1] - P[0] * P[1] / S, P[2] - P[1] * P[1] / S};
  } else {  // velocity
    const double S = P[2] + var;
    const double k0 = P[1] / S, k1 = P[2] / S;
    const double y = z - est_.velocity[i];
    est_.position[i] += k0 * y;
    est_.velocity[i] += k1 * y;
    P = {P[0] - P[1] * P[1] / S, P[1] - P[1] * P[2] / S, P[2] - P[2] * P[2] / S};
  }
}

void Estimator::step(double t, double dt, const Plant& plant) {
  const double* x = plant.x();
  const bool noisy = s_.noise;
  const double sq = std::sqrt(1.0 / dt);
  // IMU
  double gyro[3], acc[3];
  const double* fb = plant.specific_force_body();
  for (int i = 0; i < 3; ++i) {
    if (noisy) {
      gyro_bias_[i] += s_.gyro_bias_walk * std::sqrt(dt) * rng_.normal();
      accel_bias_[i] += s_.accel_bias_walk * std::sqrt(dt) * rng_.normal();
      gyro[i] = x[quad::kP + i] + gyro_bias_[i] + s_.gyro_noise_density * sq * rng_.normal();
      acc[i] = fb[i] + accel_bias_[i] + s_.accel_noise_density * sq * rng_.normal();
    } else {
      gyro[i] = x[quad::kP + i];
      acc[i] = fb[i];
    }
  }
  double w[3];
  for (int i = 0; i < 3; ++i) w[i] = gyro[i] - bias_est_[i];
  rot_integrate(est_.R.data(), w, dt);
  est_.rates = {w[0], w[1], w[2]};
  const double* R = est_.R.data();
  double a[3];
  for (int r = 0; r < 3; ++r) a[r] = R[3 * r] * acc[0] + R[3 * r + 1] * acc[1] + R[3 * r + 2] * acc[2];
  a[2] -= e_.gravity;
  kf_predict(dt, a);

  // Attitude measurement
  if (s_.attitude_rate > 0.0 && t + 1e-9 >= next_att_) {
    next_att_ += 1.0 / s_.attitude_rate;
    if (next_att_ < t) next_att_ = t + 1.0 / s_.attitude_rate;
    double Rt[9], Rm[9];
    rot_from_euler_zxy(x[quad::kPhi], x[quad::kTheta], x[quad::kPsi], Rt);
    if (noisy) {
      const double n[3] = {s_.attitude_noise * rng_.normal(), s_.attitude_noise * rng_.normal(),
                           s_.attitude_noise * rng_.normal()};
      double En[9];
      rot_exp(n, En);
      mat_mul(Rt, En, Rm);
    } else {
      std::copy(Rt, Rt + 9, Rm);
    }
    double e[3];
    rot_error(est_.R.data(), Rm, e);
    const double k = noisy ? e_.k_att : 1.0;
    const double c[3] = {k * e[0], k * e[1], k * e[2]};
    double Ec[9], out[9];
    rot_exp(c, Ec);
    mat_mul(est_.R.data(), Ec, out);
    std::copy(out, out + 9, est_.R.begin());
    for (int i = 0; i < 3; ++i) bias_est_[i] -= e_.k_bias * e[i];
  }
  // GPS
  if (s_.gps_rate > 0.0 && t + 1e-9 >= next_gps_) {
    next_gps_ += 1.0 / s_.gps_rate;
    if (next_gps_ < t) next_gps_ = t + 1.0 / s_.gps_rate;
    const double sp = noisy ? s_.gps_position_noise : 0.0;
    const double sv = noisy ? s_.gps_velocity_noise : 0.0;
    for (int i = 0; i < 3; ++i) {
      const double zp = x[quad::kX + i] + (noisy ? sp * rng_.normal() : 0.0);
      const double zv = x[quad::kVx + i] + (noisy ? sv * rng_.normal() : 0.0);
      kf_update(i, 0, zp, sp * sp);
      kf_update(i, 1, zv, sv * sv);
    }
  }
}

}  // namespace sim
}  // namespace mppi
