// kernels/launch.hpp - the core's CUDA kernels as host functions: each
// launches one kernel (defined in kernels/*.cu) with the grid, block and
// stream given, on the arguments given (no other work). The host side of the
// backend (iteration_graph.cpp, optimizer_cuda.cpp) decides the launch shapes
// and the order; these files hold only device code and its launch.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

#include "cuda/kernels/types.hpp"

namespace mppi::cuda_backend {

/// v = u + eps (eps null: the noise is in v already), rollout 0 unperturbed
/// when `nominal_rollout`, padded lanes u (`perturb`); zeroes the step and
/// terminal costs (`zero`); the per-step control constants Ru_t and c0_t; and
/// in block (0, 0) the copy of `refresh_n` 16-byte words of the refresh block
/// from mapped pinned memory (0: none). Grid (ceil(S / block), T).
void launch_perturb(dim3 grid, int block, cudaStream_t s, int K, int S, int nu, bool nominal_rollout, bool perturb,
                    bool zero, const float* eps, const float* u, float* v, double* cost, double* term,
                    const ControlTerms* ct, float* Ru, double* c0, const uint4* refresh_src, uint4* refresh_dst,
                    int refresh_n);

/// ctl(t, k): the control terms of the clamped v (fused::control_term). Grid (ceil(S / block), T).
void launch_control_terms(dim3 grid, int block, cudaStream_t s, int K, int S, int nu, const FusedControl& fc,
                          const float* v, double* ctl);

/// S_k = terminal + sum_t (cost (+ ctl when `with_control_terms`)), backwards
/// over t; per-block partial min/sum/count of finite S (grid-stride over k).
void launch_totals(bool with_control_terms, int grid, int block, cudaStream_t s, int K, int S, int T,
                   const double* cost, const double* ctl, const double* term, double* total, const Partials& part);

/// launch_totals() with the control terms computed from the clamped v
/// (fused::control_term) as each step's cost is loaded, instead of read from
/// a buffer: the same doubles, no control-terms kernel.
void launch_totals_inline_control(int grid, int block, cudaStream_t s, int K, int S, int T, int nu,
                                  const FusedControl& fc, const float* v, const double* cost, const double* term,
                                  double* total, const Partials& part);

/// Small K: the totals of kTile rollouts per block staged in `shmem` bytes of
/// shared memory (with the control terms of v when `with_control_terms`);
/// the last block computes the weights, W and the diagnostics.
void launch_totals_staged(bool with_control_terms, int grid, int block, std::size_t shmem, cudaStream_t s, int K,
                          int S, int T, int nu, const FusedControl& fc, const float* v, const double* cost,
                          const double* term, double* total, const Partials& part, const WeightArgs& wa);
/// Lets both staged-totals kernels use `shmem` bytes of dynamic shared memory
/// (needed above 48 KB). Not captured.
cudaError_t allow_staged_totals_shared_memory(std::size_t shmem);

/// temperature: adaptive, before launch_weights (one block): S_min from the
/// totals' partials, then the bisection of adaptive_temperature() with block
/// sums; writes red->lambda.
void launch_temperature(int block, cudaStream_t s, int K, int nparts, const TemperatureArgs& ta,
                        const double* total, const Partials& part, Reduced* red);

/// w_k = exp(-(S_k - S_min)/lambda) and the block sums of w and w^2; the last
/// block reduces W, the count of finite S and the diagnostics. With
/// `adaptive`, lambda is red->lambda (launch_temperature) instead of `lambda`.
void launch_weights(int grid, int block, cudaStream_t s, int K, int nparts, double lambda, bool adaptive,
                    bool first, const double* total, double* w, const Partials& part, Reduced* red,
                    unsigned int* counter, DeviceDiag* diag);

/// u_t += sum_k w_k (v_tk - u_t) / W over grid (T, slices of `chunk`
/// rollouts); `nmax` 4 (nu <= 4) or kMaxControlDim: the size of the
/// kernel's register arrays.
void launch_update(int nmax, dim3 grid, int block, cudaStream_t s, int K, int S, int nu, int chunk, const double* w,
                   const float* v, float* u, float* keep, const Reduced* red, double* upart,
                   unsigned int* counters);

/// Restores u from `keep` when no update of the replay was accepted, writes
/// the output block (out_u; with host_out, also the diagnostics and u into
/// mapped pinned memory).
void launch_finish(int grid, int block, cudaStream_t s, int T, int nu, const float* keep, float* u,
                   const DeviceDiag* diag, float* out_u, char* host_out);

/// out[(r (T+1) + t) nx + i] = x(t, i, idx[r]) for the n recorded rollouts.
void launch_gather_rollouts(int grid, int block, cudaStream_t s, int n, int steps, int nx, int S, const int* idx,
                            const float* x, float* out);

/// shift() on the device (one block): `executed` into the history (capacity
/// H, length *hist_len), u moved by one step, u_{T-1} by `tail` (TailInit).
void launch_shift(int block, cudaStream_t s, int T, int nu, int H, int tail, const float* nominal,
                  const float* executed, float* u, float* hist, int* hist_len);

}  // namespace mppi::cuda_backend
