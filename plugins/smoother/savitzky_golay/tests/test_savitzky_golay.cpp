// Savitzky-Golay smoother vs reference values from scipy.signal
// (tests/data/savgol/make_savgol_data.py).
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "savitzky_golay.hpp"

using mppi::plugins::SavitzkyGolaySmoother;
using mppi::plugins::savgol_coefficients;

namespace {

std::vector<double> load(const std::string& name) {
  const std::string path = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/data/savgol/" + name;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "missing " << path;
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

struct Case { int w, p; };
const Case kCases[] = {{51, 3}, {9, 2}, {5, 2}, {21, 4}};

}  // namespace

TEST(SavitzkyGolay, CoefficientsMatchScipy) {
  for (const auto& c : kCases) {
    const auto ref = load("coeffs_" + std::to_string(c.w) + "_" + std::to_string(c.p) + ".txt");
    const auto got = savgol_coefficients(c.w, c.p);
    ASSERT_EQ(ref.size(), got.size());
    double sum = 0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_NEAR(got[i], ref[i], 1e-6 * std::fabs(ref[i]) + 1e-12) << c.w << "," << c.p << " tap " << i;
      sum += got[i];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);  // preserves constants
  }
}

void check_filter(const std::string& mode, int w, int p, int n) {
  const auto x = load("input_" + std::to_string(n) + ".txt");
  const auto hist = load("history_" + std::to_string(n) + ".txt");
  const auto ref = load(mode + "_" + std::to_string(w) + "_" + std::to_string(p) + "_" + std::to_string(n) + ".txt");
  ASSERT_EQ(static_cast<int>(x.size()), n);
  ASSERT_EQ(static_cast<int>(ref.size()), n);
  SavitzkyGolaySmoother sg;
  sg.configure(w, p, mode, n);
  EXPECT_EQ(sg.history_length(), mode == "history" ? w / 2 : 0);
  // Two channels: the signal and its negative (interleaved layout u[t * nu + j]).
  std::vector<float> u(2 * n);
  for (int t = 0; t < n; ++t) { u[2 * t] = static_cast<float>(x[t]); u[2 * t + 1] = -static_cast<float>(x[t]); }
  const int H = w / 2;
  std::vector<float> h(2 * H);
  for (int m = 0; m < H; ++m) {
    const double v = hist[hist.size() - H + m];
    h[2 * m] = static_cast<float>(v);
    h[2 * m + 1] = -static_cast<float>(v);
  }
  sg.smooth(u.data(), n, 2, h.data(), H);
  for (int t = 0; t < n; ++t) {
    const double tol = 2e-6 * std::max(1.0, std::fabs(ref[t]));  // float output
    EXPECT_NEAR(u[2 * t], ref[t], tol) << mode << " " << w << "," << p << " n=" << n << " t=" << t;
    EXPECT_NEAR(u[2 * t + 1], -ref[t], tol);
  }
}

TEST(SavitzkyGolay, MirrorModeMatchesScipySavgolFilter) {
  for (const auto& c : kCases) {
    check_filter("mirror", c.w, c.p, 150);
    check_filter("mirror", c.w, c.p, 60);
  }
}

TEST(SavitzkyGolay, HistoryModePadsWithExecutedControls) {
  for (const auto& c : kCases) {
    check_filter("history", c.w, c.p, 150);
    check_filter("history", c.w, c.p, 60);
  }
}

TEST(SavitzkyGolay, HistoryModeWithoutHistoryFallsBackToMirror) {
  const auto x = load("input_150.txt");
  const auto ref = load("mirror_9_2_150.txt");
  SavitzkyGolaySmoother sg;
  sg.configure(9, 2, "history", 150);
  std::vector<float> u(x.begin(), x.end());
  sg.smooth(u.data(), 150, 1, nullptr, 0);
  for (int t = 0; t < 150; ++t) EXPECT_NEAR(u[t], ref[t], 2e-6 * std::max(1.0, std::fabs(ref[t])));
}

TEST(SavitzkyGolay, PolynomialsUpToTheOrderPassUnchanged) {
  SavitzkyGolaySmoother sg;
  sg.configure(11, 3, "mirror", 40);
  std::vector<float> u(40);
  for (int t = 0; t < 40; ++t) u[t] = 0.5f + 0.01f * t - 0.002f * t * t;
  const auto before = u;
  sg.smooth(u.data(), 40, 1, nullptr, 0);
  // Interior samples see a full window of the quadratic: reproduced exactly.
  for (int t = 5; t < 35; ++t) EXPECT_NEAR(u[t], before[t], 1e-5);
}

TEST(SavitzkyGolay, BadParametersAreRejectedWithOneLine) {
  SavitzkyGolaySmoother sg;
  try {
    sg.configure(50, 3, "mirror", 150);
    FAIL() << "even window accepted";
  } catch (const mppi::PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("must be odd"), std::string::npos) << e.what();
  }
  try {
    sg.configure(3, 3, "mirror", 150);
    FAIL() << "window <= order accepted";
  } catch (const mppi::PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("greater than order"), std::string::npos) << e.what();
  }
  try {
    sg.configure(51, 3, "mirror", 40);
    FAIL() << "window > T accepted";
  } catch (const mppi::PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("longer than the horizon T = 40"), std::string::npos) << e.what();
  }
  // The same through the plugin lifecycle: init() reports it with the instance name.
  SavitzkyGolaySmoother sg2;
  mppi::ParameterDeclarer decl;
  sg2.declare_parameters(decl);
  mppi::InitContext ctx;
  ctx.instance = "smoother";
  ctx.horizon = 20;  // default window 51 > 20
  std::string err;
  EXPECT_FALSE(sg2.init(ctx, &err));
  EXPECT_NE(err.find("smoother"), std::string::npos) << err;
  EXPECT_NE(err.find("longer than the horizon"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
}
