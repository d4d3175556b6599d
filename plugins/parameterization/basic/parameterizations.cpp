#include "parameterizations.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace mppi::plugins {

namespace {

bool fail(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

bool check_sizes(int horizon, int nu, std::string* error) {
  if (horizon < 1) return fail(error, fmt::format("horizon {} must be at least 1 step", horizon));
  if (nu < 1 || nu > kMaxControlDim)
    return fail(error, fmt::format("control size {} outside 1..{}", nu, kMaxControlDim));
  return true;
}

}  // namespace

// ---- direct -----------------------------------------------------------------------------

bool DirectParameterization::bind(int horizon, int nu, float dt, std::string* error) {
  (void)dt;
  if (!check_sizes(horizon, nu, error)) return false;
  T_ = horizon;
  nu_ = nu;
  return true;
}

void DirectParameterization::to_controls(const BatchView<const float>& theta, const float* anchor,
                                         const BatchView<float>& u) const {
  (void)anchor;
  for (int t = 0; t < u.steps; ++t)
    for (int j = 0; j < u.dim; ++j) {
      const float* a = theta.at(t, j);
      float* b = u.at(t, j);
      for (int l = 0; l < u.lanes; ++l) b[l] = a[l];
    }
}

void DirectParameterization::shift(float* theta, const float* tail) const {
  if (T_ > 1) std::memmove(theta, theta + nu_, sizeof(float) * (T_ - 1) * nu_);
  std::memcpy(theta + static_cast<std::size_t>(T_ - 1) * nu_, tail, sizeof(float) * nu_);
}

void DirectParameterization::from_controls(const float* u, const float* anchor, float* theta) const {
  (void)anchor;
  std::memcpy(theta, u, sizeof(float) * T_ * nu_);
}

// ---- smooth -----------------------------------------------------------------------------

void SmoothParameterization::on_declare_parameters(ParameterDeclarer& p) {
  p.add("smoothness", &smoothness_, std::vector<double>{0.0}).range(0.0, 1e12)
      .describe("action-smoothness weights w_j of the cost sum_j w_j (u_t,j - u_t-1,j)^2 per step (units of the "
                "costs per squared control unit): one value for every channel or one per control channel");
}

bool SmoothParameterization::bind(int horizon, int nu, float dt, std::string* error) {
  if (!check_sizes(horizon, nu, error)) return false;
  if (!(dt > 0.f)) return fail(error, fmt::format("dt {} s must be positive", dt));
  const int n = static_cast<int>(smoothness_.size());
  if (n != 1 && n != nu)
    return fail(error, fmt::format("smoothness has {} values but the dynamics has {} controls; give 1 value (every "
                                   "channel) or {}", n, nu, nu));
  w_.assign(nu, 0.0);
  for (int j = 0; j < nu; ++j) w_[j] = smoothness_[n == 1 ? 0 : j];
  T_ = horizon;
  nu_ = nu;
  dt_ = dt;
  return true;
}

void SmoothParameterization::to_controls(const BatchView<const float>& theta, const float* anchor,
                                         const BatchView<float>& u) const {
  const float dt = dt_;
  for (int j = 0; j < u.dim; ++j) {
    const float a = anchor[j];
    {
      const float* th = theta.at(0, j);
      float* out = u.at(0, j);
      for (int l = 0; l < u.lanes; ++l) out[l] = a + dt * th[l];
    }
    for (int t = 1; t < u.steps; ++t) {
      const float* th = theta.at(t, j);
      const float* prev = u.at(t - 1, j);
      float* out = u.at(t, j);
      for (int l = 0; l < u.lanes; ++l) out[l] = prev[l] + dt * th[l];
    }
  }
}

void SmoothParameterization::control_cost(const BatchView<const float>& u, const float* anchor, double* step) const {
  const int L = u.stride;
  for (int j = 0; j < u.dim; ++j) {
    const double w = w_[j];
    if (w == 0.0) continue;
    const float a = anchor[j];
    for (int t = 0; t < u.steps; ++t) {
      const float* cur = u.at(t, j);
      double* st = step + static_cast<std::size_t>(t) * L;
      if (t == 0) {
        for (int l = 0; l < u.lanes; ++l) {
          const double d = static_cast<double>(cur[l]) - a;
          st[l] += w * d * d;
        }
      } else {
        const float* prev = u.at(t - 1, j);
        for (int l = 0; l < u.lanes; ++l) {
          const double d = static_cast<double>(cur[l]) - prev[l];
          st[l] += w * d * d;
        }
      }
    }
  }
}

void SmoothParameterization::shift(float* theta, const float* tail) const {
  (void)tail;
  if (T_ > 1) std::memmove(theta, theta + nu_, sizeof(float) * (T_ - 1) * nu_);
  for (int j = 0; j < nu_; ++j) theta[static_cast<std::size_t>(T_ - 1) * nu_ + j] = 0.f;
}

void SmoothParameterization::from_controls(const float* u, const float* anchor, float* theta) const {
  const float inv_dt = 1.0f / dt_;
  for (int t = 0; t < T_; ++t)
    for (int j = 0; j < nu_; ++j) {
      const float prev = t == 0 ? anchor[j] : u[static_cast<std::size_t>(t - 1) * nu_ + j];
      theta[static_cast<std::size_t>(t) * nu_ + j] = (u[static_cast<std::size_t>(t) * nu_ + j] - prev) * inv_dt;
    }
}

// ---- spline -----------------------------------------------------------------------------

void SplineParameterization::on_declare_parameters(ParameterDeclarer& p) {
  p.add("knots", &knots_, knots_).range(2, 100000)
      .describe("knots per control channel, spread evenly over the horizon (2 .. horizon)");
  p.add("interpolation", &interpolation_, interpolation_).choices({"linear", "cubic"})
      .describe("between the knots: linear, or cubic (Catmull-Rom, ends extrapolated linearly)");
}

bool SplineParameterization::bind(int horizon, int nu, float dt, std::string* error) {
  (void)dt;
  if (!check_sizes(horizon, nu, error)) return false;
  if (knots_ < 2 || knots_ > horizon)
    return fail(error, fmt::format("knots {} is outside 2..horizon ({} steps); use at most one knot per step",
                                   knots_, horizon));
  if (interpolation_ != "linear" && interpolation_ != "cubic")
    return fail(error, fmt::format("interpolation '{}' is not one of linear, cubic", interpolation_));
  T_ = horizon;
  nu_ = nu;
  P_ = knots_;
  cubic_ = interpolation_ == "cubic";
  idx_.assign(static_cast<std::size_t>(T_) * 4, 0);
  w_.assign(static_cast<std::size_t>(T_) * 4, 0.f);
  for (int t = 0; t < T_; ++t) weights_at(t, &idx_[static_cast<std::size_t>(t) * 4], &w_[static_cast<std::size_t>(t) * 4]);
  old_.assign(static_cast<std::size_t>(P_) * nu_, 0.f);
  return true;
}

void SplineParameterization::weights_at(double s, int* idx, float* w) const {
  const int P = P_;
  const double x = T_ > 1 ? s * (P - 1) / (T_ - 1) : 0.0;  // in knot intervals
  int i = static_cast<int>(std::floor(x));
  i = std::clamp(i, 0, P - 2);
  const double f = x - i;
  for (int m = 0; m < 4; ++m) { idx[m] = i; w[m] = 0.f; }
  if (!cubic_) {
    idx[0] = i;
    w[0] = static_cast<float>(1.0 - f);
    idx[1] = i + 1;
    w[1] = static_cast<float>(f);
    return;
  }
  // Catmull-Rom on p_{i-1} .. p_{i+2}; a missing end knot is the linear
  // extrapolation 2 p_0 - p_1 (or 2 p_{P-1} - p_{P-2}), folded into the real ones.
  const double f2 = f * f, f3 = f2 * f;
  const double c[4] = {0.5 * (-f + 2 * f2 - f3), 0.5 * (2 - 5 * f2 + 3 * f3), 0.5 * (f + 4 * f2 - 3 * f3),
                       0.5 * (-f2 + f3)};
  double acc[4] = {0, 0, 0, 0};  // weights of knots i-1 .. i+2 (slots 0..3)
  acc[1] += c[1];
  acc[2] += c[2];
  if (i - 1 >= 0) acc[0] += c[0]; else { acc[1] += 2 * c[0]; acc[2] -= c[0]; }
  if (i + 2 <= P - 1) acc[3] += c[3]; else { acc[2] += 2 * c[3]; acc[1] -= c[3]; }
  for (int m = 0; m < 4; ++m) {
    idx[m] = std::clamp(i - 1 + m, 0, P - 1);
    w[m] = static_cast<float>(acc[m]);
  }
  if (i - 1 < 0) w[0] = 0.f;
  if (i + 2 > P - 1) w[3] = 0.f;
}

void SplineParameterization::to_controls(const BatchView<const float>& theta, const float* anchor,
                                         const BatchView<float>& u) const {
  (void)anchor;
  const int terms = cubic_ ? 4 : 2;
  for (int t = 0; t < u.steps; ++t) {
    const int* ix = &idx_[static_cast<std::size_t>(t) * 4];
    const float* w = &w_[static_cast<std::size_t>(t) * 4];
    for (int j = 0; j < u.dim; ++j) {
      float* out = u.at(t, j);
      const float* k0 = theta.at(ix[0], j);
      const float w0 = w[0];
      for (int l = 0; l < u.lanes; ++l) out[l] = w0 * k0[l];
      for (int m = 1; m < terms; ++m) {
        const float* km = theta.at(ix[m], j);
        const float wm = w[m];
        for (int l = 0; l < u.lanes; ++l) out[l] += wm * km[l];
      }
    }
  }
}

void SplineParameterization::shift(float* theta, const float* tail) const {
  std::memcpy(old_.data(), theta, sizeof(float) * P_ * nu_);
  for (int i = 0; i < P_; ++i) {
    const double s = T_ > 1 ? static_cast<double>(i) * (T_ - 1) / (P_ - 1) + 1.0 : 1.0;
    float* out = theta + static_cast<std::size_t>(i) * nu_;
    if (s > T_ - 1) {
      for (int j = 0; j < nu_; ++j) out[j] = tail[j];
      continue;
    }
    int ix[4];
    float w[4];
    weights_at(s, ix, w);
    for (int j = 0; j < nu_; ++j) {
      float v = 0.f;
      for (int m = 0; m < 4; ++m) v += w[m] * old_[static_cast<std::size_t>(ix[m]) * nu_ + j];
      out[j] = v;
    }
  }
}

void SplineParameterization::from_controls(const float* u, const float* anchor, float* theta) const {
  (void)anchor;
  for (int i = 0; i < P_; ++i) {
    const double s = T_ > 1 ? static_cast<double>(i) * (T_ - 1) / (P_ - 1) : 0.0;
    const int t0 = std::min(static_cast<int>(std::floor(s)), T_ - 1);
    const int t1 = std::min(t0 + 1, T_ - 1);
    const float f = static_cast<float>(s - t0);
    for (int j = 0; j < nu_; ++j)
      theta[static_cast<std::size_t>(i) * nu_ + j] =
          (1.f - f) * u[static_cast<std::size_t>(t0) * nu_ + j] + f * u[static_cast<std::size_t>(t1) * nu_ + j];
  }
}

}  // namespace mppi::plugins
