// mppi/dds/latest_slot.hpp - lock-free single-producer/single-consumer "latest value" slot
// (triple buffer). The producer fills back() and calls publish(); the consumer
// calls update() (true if something new arrived) and reads front(). No locks,
// no allocation: the three buffers are preallocated by the owner.
#pragma once

#include <atomic>

namespace mppi {
namespace dds {

template <class T>
class LatestSlot {
 public:
  T& back() { return buf_[back_]; }
  T& buffer(int i) { return buf_[i]; }
  /// Producer: make back() the newest value.
  void publish() { back_ = mid_.exchange(back_ | kDirty, std::memory_order_acq_rel) & kIndex; }
  /// Consumer: true if a newer value is now in front().
  bool update() {
    if ((mid_.load(std::memory_order_acquire) & kDirty) == 0) return false;
    front_ = mid_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const T& front() const { return buf_[front_]; }
  T& front() { return buf_[front_]; }

 private:
  static constexpr int kIndex = 3, kDirty = 4;
  T buf_[3];
  int back_ = 0;
  int front_ = 2;
  std::atomic<int> mid_{1};
};

}  // namespace dds
}  // namespace mppi
