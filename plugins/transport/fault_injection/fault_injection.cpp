#include "fault_injection.hpp"

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <fmt/format.h>

namespace mppi::plugins {

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kDropout: return "dropout";
    case FaultKind::kLate: return "late";
    case FaultKind::kReorder: return "reorder";
    case FaultKind::kDuplicate: return "duplicate";
    case FaultKind::kNan: return "nan";
    case FaultKind::kMapStall: return "map_stall";
    case FaultKind::kThrow: return "throw";
    case FaultKind::kClockJump: return "clock_jump";
    case FaultKind::kCount: break;
  }
  return "none";
}

bool FaultSpec::parse(const std::string& text, FaultSpec* out, std::string* error) {
  FaultSpec s;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      *error = fmt::format("--faults: '{}' is not key=value (keys: period, seed, kinds, length)", item);
      return false;
    }
    const std::string k = item.substr(0, eq), v = item.substr(eq + 1);
    try {
      if (k == "period") s.period = std::stod(v);
      else if (k == "seed") s.seed = std::stoull(v);
      else if (k == "length") s.length = std::stod(v);
      else if (k == "kinds") {
        std::stringstream ks(v);
        std::string name;
        while (std::getline(ks, name, '+')) {
          bool found = false;
          for (int i = 0; i < static_cast<int>(FaultKind::kCount); ++i)
            if (name == to_string(static_cast<FaultKind>(i))) { s.kinds.push_back(static_cast<FaultKind>(i)); found = true; }
          if (!found) {
            *error = fmt::format("--faults: unknown fault kind '{}' (dropout, late, reorder, duplicate, nan, "
                                 "map_stall, throw, clock_jump)", name);
            return false;
          }
        }
      } else {
        *error = fmt::format("--faults: unknown key '{}' (period, seed, kinds, length)", k);
        return false;
      }
    } catch (const std::exception&) {
      *error = fmt::format("--faults: '{}' is not a number", v);
      return false;
    }
  }
  if (!(s.period > 0) || !(s.length > 0)) {
    *error = "--faults: period and length must be > 0";
    return false;
  }
  if (s.kinds.empty())
    for (int i = 0; i < static_cast<int>(FaultKind::kCount); ++i) s.kinds.push_back(static_cast<FaultKind>(i));
  *out = s;
  return true;
}

FaultSchedule::FaultSchedule(const FaultSpec& spec) : spec_(spec), rng_(spec.seed) {
  std::exponential_distribution<double> gap(1.0 / spec_.period);
  start_ = 1.0 + gap(rng_);
  std::uniform_int_distribution<std::size_t> pick(0, spec_.kinds.size() - 1);
  kind_ = spec_.kinds[pick(rng_)];
}

void FaultSchedule::draw() {
  std::exponential_distribution<double> gap(1.0 / spec_.period);
  std::uniform_int_distribution<std::size_t> pick(0, spec_.kinds.size() - 1);
  start_ += spec_.length + gap(rng_);
  kind_ = spec_.kinds[pick(rng_)];
}

FaultKind FaultSchedule::next(double t, double* window_end) {
  if (t < start_) return FaultKind::kCount;
  // Episodes whose window has already passed entirely are skipped (a caller
  // that was not asked for a while, e.g. the map during a failsafe).
  while (start_ + spec_.length < t) draw();
  if (t < start_) return FaultKind::kCount;
  const FaultKind k = kind_;
  *window_end = start_ + spec_.length;
  draw();
  return k;
}

void FaultParams::declare(ParameterDeclarer& p) {
  p.add("spec", &spec, std::string("period=3,seed=1,length=0.8"))
      .describe("period=S,seed=N,length=S,kinds=a+b+... (kinds: dropout, late, reorder, duplicate, nan, map_stall, "
                "throw, clock_jump; default all)");
}

FaultSpec FaultParams::parse() const {
  FaultSpec s;
  std::string why;
  if (!FaultSpec::parse(spec, &s, &why)) throw PluginError(why);
  return s;
}

// ---------------------------------------------------------------- transport decorator

FaultInjector::FaultInjector(std::shared_ptr<Transport> inner, const FaultSpec& spec, int nx) {
  set_inner(std::move(inner));
  setup(spec, nx);
}

void FaultInjector::on_init(const InitContext& ctx) {
  if (!ctx.dynamics) throw PluginError("fault_injection needs the pipeline's dynamics (state size)");
  setup(params_.parse(), ctx.dynamics->nx());
}

void FaultInjector::setup(const FaultSpec& spec, int nx) {
  spec_ = spec;
  nx_ = nx;
  schedule_ = std::make_unique<FaultSchedule>(spec);
  held_.assign(nx, 0.f);
  nan_.assign(nx, std::numeric_limits<float>::quiet_NaN());
  history_.assign(nx, 0.f);
}

void FaultInjector::schedule(double t) {
  if (active_ != FaultKind::kCount && t >= fault_end_) active_ = FaultKind::kCount;
  if (active_ != FaultKind::kCount) return;
  double end = t;
  const FaultKind k = schedule_->next(t, &end);
  if (k == FaultKind::kCount) return;
  ++counts_[static_cast<int>(k)];
  switch (k) {
    case FaultKind::kDropout:
    case FaultKind::kLate:
      active_ = k;
      fault_end_ = end;
      break;
    case FaultKind::kReorder:
    case FaultKind::kDuplicate:
    case FaultKind::kNan:
      active_ = k;
      fault_end_ = t;  // one sample
      break;
    case FaultKind::kThrow:
      throw_pending_ = true;
      break;
    case FaultKind::kClockJump:
      clock_offset_ += 0.75;  // the clock leaps forward; states look stale until the next sample
      break;
    case FaultKind::kMapStall:  // the map decorator's (counted here, where every episode is seen)
    case FaultKind::kCount:
      break;
  }
}

StateSample FaultInjector::latest_state() {
  StateSample s = inner_->latest_state();
  const double t = inner_->now();
  schedule(t);
  if (s.x == nullptr) return s;
  s.time += clock_offset_;
  const FaultKind a = active_;
  StateSample out = s;
  switch (a) {
    case FaultKind::kDropout:  // nothing new arrives
      out.fresh = false;
      out.x = held_.data();
      out.time = held_time_;
      return out;
    case FaultKind::kLate:  // arrives, but late: the stamp is old
      out.time = s.time - spec_.length;
      break;
    case FaultKind::kReorder:  // an older sample arrives after a newer one
      out.x = history_.data();
      out.time = history_time_;
      out.fresh = true;
      active_ = FaultKind::kCount;
      return out;
    case FaultKind::kDuplicate:  // the same sample again, marked fresh
      out.x = held_.data();
      out.time = held_time_;
      out.fresh = true;
      active_ = FaultKind::kCount;
      return out;
    case FaultKind::kNan:
      out.x = nan_.data();
      out.fresh = true;
      active_ = FaultKind::kCount;
      return out;
    default:
      break;
  }
  if (s.fresh) {
    std::copy(held_.begin(), held_.end(), history_.begin());
    history_time_ = held_time_;
    std::copy(s.x, s.x + nx_, held_.begin());
    held_time_ = out.time;
  }
  return out;
}

bool FaultInjector::poll_goal(Pose* g) {
  if (throw_pending_) {  // the first call inside the cycle: the executive treats it as a failed cycle
    throw_pending_ = false;
    throw PluginError("injected fault: a plugin threw in the middle of the run");
  }
  return inner_->poll_goal(g);
}

void FaultInjector::advance_to(double t) { inner_->advance_to(t - clock_offset_); }

std::vector<Metric> FaultInjector::metrics() const {
  std::vector<Metric> m = inner_->metrics();
  std::uint64_t total = 0;
  for (int i = 0; i < static_cast<int>(FaultKind::kCount); ++i) {
    m.push_back({fmt::format("faults_{}", to_string(static_cast<FaultKind>(i))), static_cast<double>(counts_[i])});
    total += counts_[i];
  }
  m.push_back({"faults_total", static_cast<double>(total)});
  return m;
}

// ---------------------------------------------------------------- map-source decorator

void MapStallInjector::on_init(const InitContext&) {
  const FaultSpec spec = params_.parse();
  uses_stalls_ = std::find(spec.kinds.begin(), spec.kinds.end(), FaultKind::kMapStall) != spec.kinds.end();
  schedule_ = std::make_unique<FaultSchedule>(spec);
}

void MapStallInjector::update(const MapUpdateInput& in, VoxelGrid& grid) {
  if (uses_stalls_ && in.time >= stall_end_) {
    double end = in.time;
    while (true) {
      const FaultKind k = schedule_->next(in.time, &end);
      if (k == FaultKind::kCount) break;
      if (k == FaultKind::kMapStall) { stall_end_ = end; break; }
    }
  }
  if (in.time < stall_end_) {
    ++stalled_updates_;
    return;
  }
  inner_->update(in, grid);
}

std::vector<Metric> MapStallInjector::metrics() const {
  std::vector<Metric> m = inner_->metrics();
  m.push_back({"map_stalled_updates", static_cast<double>(stalled_updates_)});
  return m;
}

}  // namespace mppi::plugins
