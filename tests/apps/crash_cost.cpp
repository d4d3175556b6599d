// Test-only cost plugin `test_crash_cost`: after `after` calls of its hot path
// it reads through a null pointer (SIGSEGV), or, with `mode: abort`, calls
// abort() (SIGABRT). It exists to test the crash reporter.
#include <atomic>
#include <cstdlib>
#include <string>

#include "mppi/abi.hpp"
#include "mppi/cost.hpp"

namespace {

class CrashCost : public mppi::Cost {
 public:
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u, float* out,
                    int stride) const override {
    (void)u;
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l) out[t * stride + l] = 0.f;
    if (++calls_ > after_) {
      if (mode_ == "abort") std::abort();
      volatile float* null = nullptr;
      out[0] = *null;  // the crash under test
    }
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("after", &after_, 0).at_least(0).describe("hot-path calls before the crash");
    p.add("mode", &mode_, std::string("segv")).choices({"segv", "abort"}).describe("how it crashes");
  }

 private:
  int after_ = 0;
  std::string mode_ = "segv";
  mutable std::atomic<int> calls_{0};
};

}  // namespace

MPPI_EXPORT_PLUGIN(CrashCost, kCost, test_crash_cost, "0.0.1", "test only: crashes in its hot path");
