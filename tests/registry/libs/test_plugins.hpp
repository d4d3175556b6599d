// Small plugin classes shared by the registry's test libraries.
#pragma once

#include <vector>

#include "mppi/abi.hpp"
#include "mppi/cost.hpp"
#include "mppi/sampler.hpp"

namespace mppi_test {

/// A cost that returns a constant (so a test can tell which library made it).
class ConstantCost : public mppi::Cost {
 public:
  explicit ConstantCost(float value = 1.f) : value_(value) {}
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>&,
                    float* out, int stride) const override {
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) out[t * stride + l] = value_;
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("value", &value_, value_).range(0.0, 100.0).unit("1").describe("the constant cost");
  }
  float value_;
};

class ZeroSampler : public mppi::Sampler {
 public:
  std::vector<double> covariance() const override { return {1.0}; }
  void sample(const mppi::NoiseKey&, const mppi::BatchView<float>& eps) const override {
    for (int t = 0; t < eps.steps; ++t)
      for (int j = 0; j < eps.dim; ++j)
        for (int l = 0; l < eps.lanes; ++l) eps(t, j, l) = 0.f;
  }
};

}  // namespace mppi_test

/// A manifest record written by hand (tests of ABI checks and broken factories).
#define MPPI_TEST_MANIFEST(sym, abi, kind, align, name, factory)                      \
  extern "C" __attribute__((visibility("default"), used, section(".mppi_manifest"))) \
  const ::mppi::Manifest sym = {::mppi::kManifestMagic,                               \
                                abi,                                                  \
                                static_cast<std::uint32_t>(::mppi::PluginKind::kind), \
                                align,                                                \
                                0u,                                                   \
                                name,                                                 \
                                "0.0.1",                                              \
                                factory,                                              \
                                MPPI_DETAIL_COMPILER,                                 \
                                "hand-written manifest for a registry test"}
