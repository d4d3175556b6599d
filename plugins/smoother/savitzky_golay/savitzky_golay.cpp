#include "savitzky_golay.hpp"

#include <Eigen/Core>
#include <Eigen/QR>
#include <fmt/format.h>

#include "mppi/abi.hpp"

namespace mppi::plugins {

std::vector<double> savgol_coefficients(int window, int order) {
  const int half = window / 2;
  // A(i, p) = (i - half)^p; the smoothed centre value is e0' (A'A)^-1 A' y,
  // i.e. the first row of the pseudo-inverse of A. Solved by QR in double.
  Eigen::MatrixXd A(window, order + 1);
  for (int i = 0; i < window; ++i) {
    double v = 1.0;
    for (int p = 0; p <= order; ++p) {
      A(i, p) = v;
      v *= static_cast<double>(i - half);
    }
  }
  const Eigen::MatrixXd pinv = A.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(window, window));
  std::vector<double> c(window);
  for (int i = 0; i < window; ++i) c[i] = pinv(0, i);
  return c;
}

void SavitzkyGolaySmoother::on_declare_parameters(ParameterDeclarer& p) {
  p.add("window", &window_, 51).range(1, 100001)
      .describe("window length in steps (odd, greater than order, at most the horizon T)");
  p.add("order", &order_, 3).range(0, 20).describe("degree of the fitted polynomial");
  p.add("mode", &mode_, std::string("mirror")).choices({"mirror", "history"})
      .describe("edge handling: mirror (scipy savgol_filter mode='mirror') or history (pad the "
                "left edge with the last executed controls)");
}

bool SavitzkyGolaySmoother::on_validate(std::string* error) const {
  if (window_ < 1 || window_ % 2 == 0) {
    *error = fmt::format("window = {} must be odd; use {} or {}", window_, window_ > 1 ? window_ - 1 : 1,
                         window_ + 1);
    return false;
  }
  if (order_ < 0 || window_ <= order_) {
    *error = fmt::format("window = {} must be greater than order = {}", window_, order_);
    return false;
  }
  if (mode_ != "mirror" && mode_ != "history") {
    *error = fmt::format("mode '{}' is not one of mirror, history", mode_);
    return false;
  }
  return true;
}

void SavitzkyGolaySmoother::on_init(const InitContext& ctx) { prepare(ctx.horizon); }

void SavitzkyGolaySmoother::configure(int window, int order, const std::string& mode, int horizon) {
  window_ = window;
  order_ = order;
  mode_ = mode;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare(horizon);
}

void SavitzkyGolaySmoother::prepare(int horizon) {
  if (horizon < 1) throw PluginError(fmt::format("horizon T = {} must be at least 1", horizon));
  if (window_ > horizon)
    throw PluginError(fmt::format("window = {} is longer than the horizon T = {}; use an odd window <= {}",
                                  window_, horizon, horizon % 2 ? horizon : horizon - 1));
  coeffs_ = savgol_coefficients(window_, order_);
  max_horizon_ = horizon;
  pad_.assign(static_cast<std::size_t>(horizon + 2 * (window_ / 2)), 0.0);
}

namespace {
// scipy.ndimage 'mirror' index: reflect about the end samples (period 2(n-1)).
inline int mirror_index(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * (n - 1);
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}
}  // namespace

void SavitzkyGolaySmoother::smooth(float* u, int horizon, int nu, const float* history,
                                   int history_len) const {
  if (horizon < 1 || horizon > max_horizon_) return;  // not prepared for this size
  const int half = window_ / 2;
  const bool use_history = mode_ == "history";
  double* pad = pad_.data();
  const double* c = coeffs_.data();
  for (int j = 0; j < nu; ++j) {
    // pad[half + t] = u[t]; edges by mode.
    for (int t = 0; t < horizon; ++t) pad[half + t] = u[static_cast<std::size_t>(t) * nu + j];
    for (int m = 1; m <= half; ++m) {
      double left;
      if (use_history && m <= history_len) {
        left = history[static_cast<std::size_t>(history_len - m) * nu + j];
      } else {
        left = u[static_cast<std::size_t>(mirror_index(-m, horizon)) * nu + j];
      }
      pad[half - m] = left;
      pad[half + horizon - 1 + m] = u[static_cast<std::size_t>(mirror_index(horizon - 1 + m, horizon)) * nu + j];
    }
    for (int t = 0; t < horizon; ++t) {
      const double* x = pad + t;
      double s = 0.0;
      for (int i = 0; i < window_; ++i) s += c[i] * x[i];
      u[static_cast<std::size_t>(t) * nu + j] = static_cast<float>(s);
    }
  }
}

}  // namespace mppi::plugins
