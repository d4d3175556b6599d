// kernels/types.hpp - launch constants and the layouts the core's kernels and
// the host side of the CUDA backend share (host code, no device code).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mppi/cuda.hpp"

namespace mppi::cuda_backend {

constexpr int kThreads = 256;      // block size of the core's kernels
constexpr int kMaxRedBlocks = 264;  // grid of the reductions over K (2 x 132 SMs), fixed by K only
constexpr int kUpdateChunk = 8192;  // rollouts per block of the update (K / kUpdateChunk slices per step)
constexpr int kTile = 16;           // rollouts per block of the staged totals
constexpr int kStagedThreads = 512; // their block size
constexpr int kMaxUpdateThreads = 512;
constexpr int kStagedMaxK = 8192;   // up to this K: staged totals, the weights in their last block
constexpr std::size_t kStagedMaxShared = 200 * 1024;  // their T x kTile doubles (opt-in above 48 KB)

/// Diagnostics written by the device (head of the output block).
struct DeviceDiag {
  double ess;
  double min_cost;
  double mean_cost;
  double lambda;              // temperature of the last update's weights
  std::int32_t rejected;      // last update
  std::int32_t all_rejected;  // last update
  std::int32_t any_update;    // any update of this replay accepted
  std::int32_t rejected_sum;  // over the updates of this replay
  std::int32_t error;         // reserved
  std::int32_t pad;
};
constexpr std::size_t kDiagBytes = 64;
static_assert(sizeof(DeviceDiag) <= kDiagBytes, "diag block");

/// W and the count of finite S, reduced once by the weights kernel's last block.
struct Reduced {
  double W;
  int finite;
  int pad;
  double lambda;  // temperature adaptive: the chosen lambda (temperature kernel)
};

/// temperature: adaptive (ProblemSetup): bisection on log lambda in
/// [log_lo, log_hi], `steps` halvings, towards ESS >= goal.
struct TemperatureArgs {
  bool adaptive;
  double goal;
  double log_lo, log_hi;
  int steps;
};

/// Partial results of the reductions over rollouts, one entry per block.
struct Partials {
  double* min;        // finite min of S
  double* sum;        // finite sum of S
  int* finite;        // count of finite S
  double* wsum;       // sum of unnormalised weights
  double* w2sum;      // sum of their squares
};

/// What the weights need besides the totals: lambda (or how to choose it), whether this is the
/// replay's first update (diagnostics restart), and where W, the weights,
/// the blocks-done counter and the diagnostics go.
struct WeightArgs {
  double lambda;         // the weights use 1 / lambda, as compute_weights() does
  TemperatureArgs temp;  // adaptive: the last block chooses lambda itself
  bool first;
  double* w;
  Reduced* red;
  unsigned int* counter;
  DeviceDiag* diag;
};

using ControlTerms = DeviceControlTerms;  // R = lambda Sigma^-1 (float as the CPU's Rf_, and double)

}  // namespace mppi::cuda_backend
