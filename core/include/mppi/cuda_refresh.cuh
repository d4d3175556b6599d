// mppi/cuda_refresh.cuh - a plugin's per-replay values on the device, for a
// CudaPart (mppi/cuda.hpp) that returns refresh_bytes() == sizeof(T).
//
// Driven by the core, the part's slice of the core's refresh block holds the
// values (bind_refresh() hands its host and device addresses; the core copies
// the whole block once per replay). Driven without the core's block (no
// bind_refresh() call, e.g. a test enqueueing the part itself), the slot keeps
// its own device and pinned host buffers and enqueue_copy() copies them.
// Use: bind() from bind_refresh(), prepare() from prepare(), write() from
// before_replay(), enqueue_copy() from enqueue_refresh(), device() in the
// kernels' arguments. Include it from .cu files only (it needs the CUDA runtime).
#pragma once

#include <cuda_runtime.h>

#include <cstring>
#include <string>

#include "mppi/cuda.hpp"

namespace mppi {

template <class T>
class RefreshSlot {
 public:
  RefreshSlot() = default;
  RefreshSlot(const RefreshSlot&) = delete;
  RefreshSlot& operator=(const RefreshSlot&) = delete;
  ~RefreshSlot() {
    if (d_) cudaFree(d_);
    if (h_) cudaFreeHost(h_);
  }

  /// The core's slice (CudaPart::bind_refresh()).
  void bind(void* host, const void* device) {
    bound_h_ = static_cast<T*>(host);
    bound_d_ = static_cast<const T*>(device);
  }
  /// Before capture: without the core's slice, allocate the own buffers
  /// (once); write `value` and, into the own device buffer, upload it. False
  /// with a one-line reason naming `what` on failure.
  bool prepare(const T& value, const char* what, std::string* error) {
    if (!bound_h_ && !d_) {
      cudaError_t e = cudaMalloc(&d_, sizeof(T));
      if (e == cudaSuccess) e = cudaMallocHost(&h_, sizeof(T));
      if (e != cudaSuccess) {
        cudaGetLastError();
        *error = std::string("cannot allocate ") + what + " (" + std::to_string(sizeof(T)) +
                 " bytes, device and pinned): " + cudaGetErrorString(e);
        return false;
      }
    }
    write(value);
    if (!bound_h_ && cudaMemcpy(d_, h_, sizeof(T), cudaMemcpyHostToDevice) != cudaSuccess) {
      cudaGetLastError();
      *error = std::string("cannot initialise ") + what + " on the device";
      return false;
    }
    return true;
  }
  /// Host side, before each replay: the values the next replay reads.
  void write(const T& value) { std::memcpy(bound_h_ ? bound_h_ : h_, &value, sizeof(T)); }
  /// Captured: the own buffers' copy (nothing with the core's slice: the core copies it).
  void enqueue_copy(CudaStream stream) {
    if (bound_d_ || !d_) return;
    cudaMemcpyAsync(d_, h_, sizeof(T), cudaMemcpyHostToDevice, static_cast<cudaStream_t>(stream));
  }
  /// The device copy the kernels read (stable for the optimizer's life).
  const T* device() const { return bound_d_ ? bound_d_ : d_; }

 private:
  T* d_ = nullptr;                // own device buffer
  T* h_ = nullptr;                // own pinned host buffer
  T* bound_h_ = nullptr;          // the core's slice (host)
  const T* bound_d_ = nullptr;    // and its device copy
};

}  // namespace mppi
