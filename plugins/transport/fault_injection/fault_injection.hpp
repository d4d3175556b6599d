// Fault injection for soak tests: decorators that corrupt what passes
// through them, on a deterministic schedule (mppi_run --faults SPEC adds
// both; in YAML: `transport: {..., decorators: [{plugin: fault_injection,
// params: {...}}]}` and `map: {..., decorators: [{plugin: fault_map_stall}]}`).
//   fault_injection (transport decorator): dropout (nothing new arrives), late
//     (old stamps), reorder (an older sample after a newer one), duplicate,
//     nan (a non-finite state), throw (an exception inside the cycle, from
//     poll_goal()), clock_jump (the clock leaps 0.75 s forward);
//   fault_map_stall (map-source decorator): map_stall (the map source's
//     update() is skipped for an episode).
// SPEC (the `spec` parameter, or --faults) is a comma-separated list of key=value:
//   period=S      mean seconds between faults (default 3)
//   seed=N        fault schedule seed (default 1)
//   kinds=a+b+..  subset of: dropout, late, reorder, duplicate, nan, map_stall, throw, clock_jump
//                 (default: all)
//   length=S      duration of dropout / late / map_stall episodes (default 0.8)
// The schedule is a function of time alone (episode i starts at
// T_i = T_{i-1} + length + gap_i, gaps exponential with mean `period`, kinds
// drawn uniformly, all from `seed`): both decorators, each on its own clock,
// see the same episodes.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mppi/map_source.hpp"
#include "mppi/transport.hpp"

namespace mppi::plugins {

enum class FaultKind : int { kDropout, kLate, kReorder, kDuplicate, kNan, kMapStall, kThrow, kClockJump, kCount };
const char* to_string(FaultKind k);

struct FaultSpec {
  double period = 3.0;
  std::uint64_t seed = 1;
  double length = 0.8;
  std::vector<FaultKind> kinds;
  /// Parses SPEC; false + one-line reason on error.
  static bool parse(const std::string& text, FaultSpec* out, std::string* error);
};

/// The episodes of a FaultSpec in time order; query with non-decreasing times.
class FaultSchedule {
 public:
  explicit FaultSchedule(const FaultSpec& spec);
  /// Advances to time t. Returns the kind of an episode that starts at or
  /// before t and was not returned before (kCount if none); *window_end is
  /// the end of that episode.
  FaultKind next(double t, double* window_end);

 private:
  void draw();
  FaultSpec spec_;
  std::mt19937_64 rng_;
  double start_ = 0.0;
  FaultKind kind_ = FaultKind::kCount;
};

/// The parameters both decorators declare.
struct FaultParams {
  std::string spec;
  void declare(ParameterDeclarer& p);
  FaultSpec parse() const;  ///< throws PluginError with the one-line reason
};

class FaultInjector final : public TransportDecorator {
 public:
  FaultInjector() = default;
  /// Direct use (tests): wraps `inner` (initialised) for a state of nx values.
  FaultInjector(std::shared_ptr<Transport> inner, const FaultSpec& spec, int nx);
  double now() const override { return inner_->now() + clock_offset_; }
  StateSample latest_state() override;
  bool poll_goal(Pose* g) override;
  void send_command(const CommandOut& c) override {
    // Commands carry the controller's (jumped) clock: give the inner transport
    // its own clock back, as advance_to does, or each jump delays every later
    // command by the jump (model_sim applies a command at its stamp).
    CommandOut inner = c;
    inner.time -= clock_offset_;
    inner_->send_command(inner);
  }
  void advance_to(double t) override;
  std::vector<Metric> metrics() const override;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override { params_.declare(p); }
  void on_init(const InitContext& ctx) override;

 private:
  void setup(const FaultSpec& spec, int nx);
  void schedule(double t);
  FaultParams params_;
  FaultSpec spec_;
  std::unique_ptr<FaultSchedule> schedule_;
  int nx_ = 0;
  double fault_end_ = 0, clock_offset_ = 0;
  FaultKind active_ = FaultKind::kCount;
  bool throw_pending_ = false;
  std::vector<float> held_, nan_, history_;  // preallocated
  double held_time_ = 0, history_time_ = 0;
  std::array<std::uint64_t, static_cast<int>(FaultKind::kCount)> counts_{};
};

class MapStallInjector final : public MapSourceDecorator {
 public:
  void update(const MapUpdateInput& in, VoxelGrid& grid) override;
  std::vector<Metric> metrics() const override;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override { params_.declare(p); }
  void on_init(const InitContext& ctx) override;

 private:
  FaultParams params_;
  std::unique_ptr<FaultSchedule> schedule_;
  bool uses_stalls_ = false;
  double stall_end_ = -1.0;
  std::uint64_t stalled_updates_ = 0;
};

}  // namespace mppi::plugins
