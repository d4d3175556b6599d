// run_metrics.hpp - a metric of an executive run (mppi::RunResult) by key.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "mppi/executive.hpp"

namespace mppi_test {

/// The value of metric `key` in `r.metrics`; NaN and a test failure if the run has none.
inline double metric(const mppi::RunResult& r, const std::string& key) {
  for (const auto& m : r.metrics)
    if (m.key == key) return m.value;
  ADD_FAILURE() << "the run has no metric '" << key << "'";
  return std::nan("");
}

}  // namespace mppi_test
