// loop_records.hpp - what the control loop hands to the executive's writer
// thread: timing rows and rare events (failsafe, plugin errors, goals,
// progress) through one preallocated single-producer single-consumer ring, so
// that the loop itself does no formatting, allocation, locking or I/O. The
// writer formats the rows into timing.csv and logs the events, in the order
// the loop pushed them. Internal to mppi_core (tests include core/src).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace mppi {

struct TimingRow {
  std::uint64_t iteration;
  double time;
  double sample, rollout, cost, update, smooth, total, cycle;
  double ess, min_cost, mean_cost;
  double lambda;  // temperature of the last update's weights
  int rejected;
  int failsafe;
  int goal;
};

/// Rare events of the control loop, logged by the writer thread (the loop
/// itself neither formats nor logs). Text is the same as before.
enum class EventCode : std::uint8_t {
  kFailsafeEngaged,   // v0 elapsed, v1 seconds since the last state (warn)
  kFailsafeReleased,  // v0 elapsed (info)
  kCycleFailed,       // v0 elapsed, text = the exception's message (error)
  kGoalRefused,       // v0..v2 goal (warn)
  kGoalAccepted,      // v0..v2 goal (info)
  kProgress,          // v0 elapsed, v1 goal number, v2 iteration ms, v3 mean ms (info)
};
constexpr int kEventText = 80;      // text bytes per record
constexpr int kEventMaxChunks = 8;  // longer texts are cut (with "...")

struct EventRecord {
  double v[4];
  EventCode code;
  std::uint8_t len;   // bytes used in text
  bool more;          // a kText record with the continuation follows
  bool cut;           // the text was longer than kEventMaxChunks records
  char text[kEventText];
};

/// One entry of the writer ring: a timing row, an event, or the continuation
/// of an event's text. Trivially copyable, fixed size.
struct LoopRecord {
  enum Kind : std::uint8_t { kRow, kEvent, kText };
  Kind kind = kRow;
  union {
    TimingRow row;
    EventRecord ev;
  };
  LoopRecord() : row{} {}
};
static_assert(std::is_trivially_copyable<TimingRow>::value && std::is_trivially_copyable<EventRecord>::value,
              "ring records are copied as bytes");

/// Single-producer single-consumer ring of fixed capacity; the producer never
/// blocks (a full ring counts a drop; the writer keeps up at 50 Hz easily).
class TimingRing {
 public:
  explicit TimingRing(std::size_t cap) : buf_(cap) {}
  bool push(const LoopRecord& r) {
    const auto h = head_.load(std::memory_order_relaxed);
    const auto t = tail_.load(std::memory_order_acquire);
    if (h - t >= buf_.size()) { dropped_.fetch_add(1, std::memory_order_relaxed); return false; }
    buf_[h % buf_.size()] = r;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  template <class F> std::size_t drain(F&& f) {
    auto t = tail_.load(std::memory_order_relaxed);
    const auto h = head_.load(std::memory_order_acquire);
    std::size_t n = 0;
    for (; t < h; ++t, ++n) f(buf_[t % buf_.size()]);
    tail_.store(t, std::memory_order_release);
    return n;
  }
  std::uint64_t dropped() const { return dropped_.load(); }
 private:
  std::vector<LoopRecord> buf_;
  std::atomic<std::uint64_t> head_{0}, tail_{0}, dropped_{0};
};

/// Control-thread side of the event records: no allocation, no locking, no I/O.
inline void push_event(TimingRing& ring, EventCode code, double v0, double v1 = 0, double v2 = 0, double v3 = 0,
                const char* text = nullptr) {
  LoopRecord rec;
  rec.kind = LoopRecord::kEvent;
  rec.ev.v[0] = v0;
  rec.ev.v[1] = v1;
  rec.ev.v[2] = v2;
  rec.ev.v[3] = v3;
  rec.ev.code = code;
  const std::size_t n = text ? std::strlen(text) : 0;
  std::size_t at = 0;
  for (int chunk = 0;; ++chunk) {
    const std::size_t len = std::min<std::size_t>(n - at, kEventText);
    std::memcpy(rec.ev.text, text ? text + at : "", len);
    rec.ev.len = static_cast<std::uint8_t>(len);
    at += len;
    rec.ev.more = at < n && chunk + 1 < kEventMaxChunks;
    rec.ev.cut = !rec.ev.more && at < n;
    if (!ring.push(rec) || !rec.ev.more) return;
    rec.kind = LoopRecord::kText;
  }
}

/// Writer-thread side: feeds records in ring order and calls on_event(ev,
/// text) once per complete event (text reassembled from its records; "..."
/// appended where it was cut or where the ring lost its continuation) and
/// on_row(row) per timing row.
class EventAssembler {
 public:
  template <class OnEvent, class OnRow>
  void feed(const LoopRecord& r, OnEvent&& on_event, OnRow&& on_row) {
    if (r.kind == LoopRecord::kText && pending_) {
      text_.append(r.ev.text, r.ev.len);
      if (!r.ev.more) {
        pending_ = false;
        if (r.ev.cut) text_ += "...";
        on_event(ev_, text_);
      }
      return;
    }
    flush(on_event);
    if (r.kind == LoopRecord::kEvent) {
      ev_ = r.ev;
      text_.assign(r.ev.text, r.ev.len);
      if (r.ev.more) {
        pending_ = true;
        return;
      }
      if (r.ev.cut) text_ += "...";
      on_event(ev_, text_);
    } else if (r.kind == LoopRecord::kRow) {
      on_row(r.row);
    }
  }
  /// An event still waiting for its continuation is emitted as it is.
  template <class OnEvent>
  void flush(OnEvent&& on_event) {
    if (!pending_) return;
    pending_ = false;
    text_ += "...";
    on_event(ev_, text_);
  }

 private:
  bool pending_ = false;
  EventRecord ev_{};
  std::string text_;
};

}  // namespace mppi
