// device_buffer.hpp - owned device and pinned host memory of the CUDA backend
// (move-only; freed on destruction). An allocation failure is one line that
// names the buffer, its size, the problem sizes and (device memory) what is
// free on the device.
#pragma once

#include <cstddef>
#include <string>
#include <utility>

namespace mppi::cuda_backend {

namespace detail {
/// cudaMalloc of `bytes`; on failure null with the message in *error.
bool device_allocate(void** p, std::size_t bytes, const char* what, const std::string& sizes, std::string* error);
void device_release(void* p);
/// Pinned host memory of `bytes`; with `device` non-null, mapped into the
/// device's address space where the device can (*device: its device pointer,
/// null where it cannot, the memory then plain pinned).
bool pinned_allocate(void** p, void** device, std::size_t bytes, const char* what, const std::string& sizes,
                     std::string* error);
void pinned_release(void* p);
}  // namespace detail

/// n elements of T in device memory.
template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      reset();
      p_ = std::exchange(o.p_, nullptr);
      n_ = std::exchange(o.n_, 0);
    }
    return *this;
  }
  ~DeviceBuffer() { reset(); }

  /// Replaces the buffer by n new elements (contents undefined). `what`
  /// names the buffer in the message, `sizes` the problem.
  bool allocate(std::size_t n, const char* what, const std::string& sizes, std::string* error) {
    reset();
    void* p = nullptr;
    if (!detail::device_allocate(&p, n * sizeof(T), what, sizes, error)) return false;
    p_ = static_cast<T*>(p);
    n_ = n;
    return true;
  }
  void reset() {
    if (p_) detail::device_release(p_);
    p_ = nullptr;
    n_ = 0;
  }
  T* get() const { return p_; }
  std::size_t size() const { return n_; }
  std::size_t bytes() const { return n_ * sizeof(T); }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

/// n elements of T in pinned (page-locked) host memory, optionally mapped
/// into the device's address space.
template <class T>
class PinnedBuffer {
 public:
  PinnedBuffer() = default;
  PinnedBuffer(const PinnedBuffer&) = delete;
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  PinnedBuffer(PinnedBuffer&& o) noexcept
      : p_(std::exchange(o.p_, nullptr)), d_(std::exchange(o.d_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  PinnedBuffer& operator=(PinnedBuffer&& o) noexcept {
    if (this != &o) {
      reset();
      p_ = std::exchange(o.p_, nullptr);
      d_ = std::exchange(o.d_, nullptr);
      n_ = std::exchange(o.n_, 0);
    }
    return *this;
  }
  ~PinnedBuffer() { reset(); }

  /// Plain pinned memory.
  bool allocate(std::size_t n, const char* what, const std::string& sizes, std::string* error) {
    return allocate_impl(n, false, what, sizes, error);
  }
  /// Pinned memory mapped into the device's address space where the device
  /// can map host memory (device() is then its device pointer; else null and
  /// the memory is plain pinned).
  bool allocate_mapped(std::size_t n, const char* what, const std::string& sizes, std::string* error) {
    return allocate_impl(n, true, what, sizes, error);
  }
  void reset() {
    if (p_) detail::pinned_release(p_);
    p_ = nullptr;
    d_ = nullptr;
    n_ = 0;
  }
  T* get() const { return p_; }
  /// The device address of mapped memory, or null.
  T* device() const { return d_; }
  std::size_t size() const { return n_; }
  std::size_t bytes() const { return n_ * sizeof(T); }

 private:
  bool allocate_impl(std::size_t n, bool mapped, const char* what, const std::string& sizes, std::string* error) {
    reset();
    void* p = nullptr;
    void* d = nullptr;
    if (!detail::pinned_allocate(&p, mapped ? &d : nullptr, n * sizeof(T), what, sizes, error)) return false;
    p_ = static_cast<T*>(p);
    d_ = static_cast<T*>(d);
    n_ = n;
    return true;
  }
  T* p_ = nullptr;
  T* d_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace mppi::cuda_backend
