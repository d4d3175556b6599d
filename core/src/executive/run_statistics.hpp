// run_statistics.hpp - the run's figures for summary.json: iteration times
// (Welford mean and deviation, maximum), resident memory (from a pre-opened
// /proc/self/statm, no allocation), and the counters of the loop's
// collaborators, gathered at the end. Internal to mppi_core.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "mppi/transport.hpp"

namespace mppi {

class RunStatistics {
 public:
  RunStatistics() : statm_fd_(open("/proc/self/statm", O_RDONLY | O_CLOEXEC)) { rss_start_ = rss_max_ = rss_mib(); }
  ~RunStatistics() {
    if (statm_fd_ >= 0) close(statm_fd_);
  }
  RunStatistics(const RunStatistics&) = delete;
  RunStatistics& operator=(const RunStatistics&) = delete;

  void add_iteration(double ms) {
    ++n_;
    const double d = ms - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d * (ms - mean_);
    max_ = std::max(max_, ms);
    if ((n_ & 1023u) == 0) {  // memory every 1024 iterations
      const double rss = rss_mib();
      rss_max_ = std::max(rss_max_, rss);
      if (rss_after_warmup_ == 0.0) rss_after_warmup_ = rss;
    }
  }
  std::uint64_t iterations() const { return n_; }
  double mean_ms() const { return mean_; }

  /// Appends the timing and memory figures.
  void append(std::vector<Metric>* m) const {
    const double sd = n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0;
    m->push_back({"mppi_ms_mean", mean_});
    m->push_back({"mppi_ms_std", sd});
    m->push_back({"mppi_ms_max", max_});
    m->push_back({"iterations", static_cast<double>(n_)});
  }
  void append_memory(std::vector<Metric>* m) const {
    const double end = rss_mib();
    m->push_back({"rss_start_mib", rss_start_});
    m->push_back({"rss_after_warmup_mib", rss_after_warmup_});
    m->push_back({"rss_end_mib", end});
    m->push_back({"rss_max_mib", std::max(rss_max_, end)});
  }

 private:
  double rss_mib() const {
    if (statm_fd_ < 0) return 0.0;
    char buf[128];
    const ssize_t n = pread(statm_fd_, buf, sizeof(buf) - 1, 0);
    if (n <= 0) return 0.0;
    buf[n] = 0;
    unsigned long size = 0, resident = 0;
    if (std::sscanf(buf, "%lu %lu", &size, &resident) != 2) return 0.0;
    return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
  }
  int statm_fd_ = -1;
  std::uint64_t n_ = 0;
  double mean_ = 0, m2_ = 0, max_ = 0;
  double rss_start_ = 0, rss_max_ = 0, rss_after_warmup_ = 0;
};

}  // namespace mppi
