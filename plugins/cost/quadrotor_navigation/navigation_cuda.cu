// GPU half of quadrotor_navigation: one thread per (step, rollout), the voxel
// map read from the core's device copy (DeviceBatch::map, uploaded where it
// changed), the reference-dependent tables (NavCostParams) in a device buffer
// refreshed every replay by a captured copy from pinned host memory written
// in before_replay(). Same formula and order of operations as the CPU path.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>

#include "quadrotor_navigation.hpp"

namespace mppi::plugins {

namespace {


struct NavStatic {
  int use_map;
  float collision_radius;
  float terminal_weight;
};

__device__ __forceinline__ int cell_at(const DeviceMap& m, float x, float y, float z) {
  const float fx = (x - m.origin[0]) * m.inv_resolution[0], fy = (y - m.origin[1]) * m.inv_resolution[1],
              fz = (z - m.origin[2]) * m.inv_resolution[2];
  if (!(fx >= 0.f && fy >= 0.f && fz >= 0.f)) return m.outside;
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  if (ix >= m.size[0] || iy >= m.size[1] || iz >= m.size[2]) return m.outside;
  return m.cells[(static_cast<long long>(iz) * m.size[1] + iy) * m.size[0] + ix];
}

__device__ __forceinline__ void map_terms(const DeviceMap& m, const quad::NavCostParams& P, float radius, float x,
                                          float y, float z, float* collides, float* penalty) {
  const float lim = 1e7f;
  if (!(fabsf(x) < lim && fabsf(y) < lim && fabsf(z) < lim)) {
    const int so = m.outside + 1;
    *collides = P.cell_collides[so];
    *penalty = P.cell_penalty[so];
    return;
  }
  int sl = cell_at(m, x, y, z) + 1;
  float c = P.cell_collides[sl], p = P.cell_penalty[sl];
  if (radius > 0.f) {
    const float off[6][3] = {{radius, 0, 0}, {-radius, 0, 0}, {0, radius, 0},
                             {0, -radius, 0}, {0, 0, radius}, {0, 0, -radius}};
#pragma unroll
    for (int i = 0; i < 6; ++i) {
      sl = cell_at(m, x + off[i][0], y + off[i][1], z + off[i][2]) + 1;
      c = fmaxf(c, P.cell_collides[sl]);
      p = fmaxf(p, P.cell_penalty[sl]);
    }
  }
  *collides = c;
  *penalty = p;
}

// quad::wrap_angle_fast and quad::cos_abs_below with every operation rounded
// separately (no FMA contraction), so that the GPU matches the CPU bit for bit.
__device__ __forceinline__ float clamp_4e6(float y) { return y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y); }
__device__ __forceinline__ float wrap_fast_rn(float a) {
  const float kRound = 12582912.0f;
  const float y = clamp_4e6(__fmul_rn(a, 0.159154943091895336f));
  const float j = __fsub_rn(__fadd_rn(y, kRound), kRound);
  const float r = __fsub_rn(a, __fmul_rn(j, 6.28125f));
  return __fsub_rn(r, __fmul_rn(j, 1.93530717958e-3f));
}
__device__ __forceinline__ bool cos_abs_below_rn(float a, float acos_threshold) {
  const float kRound = 12582912.0f;
  const float y = clamp_4e6(__fmul_rn(a, 0.318309886183790672f));
  const float j = __fsub_rn(__fadd_rn(y, kRound), kRound);
  float u = __fsub_rn(a, __fmul_rn(j, 3.140625f));
  u = __fsub_rn(u, __fmul_rn(j, 9.67653589793e-4f));
  return fabsf(u) > acos_threshold;
}

__device__ __forceinline__ float goal_term(const quad::NavCostParams& P, const NavStatic& st, const float* xt,
                                           long long s) {
  // Non-zero weights in ascending index: the CPU's active list, read at replay
  // time (the slow/fast switch may change which entries are active).
  (void)st;
  float acc = 0.f;
  for (int i = 0; i < quad::kStateDim; ++i) {
    if (P.q[i] != 0.f) {
      const float d0 = __fsub_rn(xt[i * s], P.x_des[i]);
      float d = d0;
      if (i == quad::kPsi) d = wrap_fast_rn(d0);  // quad::wrap_angle_fast, no FMA
      acc = __fadd_rn(acc, __fmul_rn(__fmul_rn(P.q[i], d), d));
    }
    // The optional linear tail of the horizontal part (quad::nav_position_tail).
    if (i == quad::kY && P.pos_linear_sq > 0.f && acc > P.pos_linear_sq)
      acc = __fsub_rn(__fmul_rn(2.f, __fsqrt_rn(__fmul_rn(acc, P.pos_linear_sq))), P.pos_linear_sq);
  }
  return acc;
}

__global__ void navigation_kernel(DeviceBatch b, NavStatic st, const quad::NavCostParams* __restrict__ Pd,
                                  const float* __restrict__ x, double weight, double* __restrict__ out,
                                  double* __restrict__ term) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;  // 0..T-1 running cost of x[t+1]; T terminal cost of x[T]
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  const quad::NavCostParams& P = *Pd;
  const bool terminal = t == b.horizon;
  const float* xt = x + static_cast<long long>(terminal ? b.horizon : t + 1) * quad::kStateDim * s + k;
  if (terminal) {
    if (st.terminal_weight == 0.f) return;
    const float g = goal_term(P, st, xt, s);
    term[k] += weight * static_cast<double>((g == g) ? __fmul_rn(st.terminal_weight, g) : P.w_collision);
    return;
  }
  const float acc = goal_term(P, st, xt, s);
  const float z = xt[quad::kZ * s], vx = xt[quad::kVx * s], vy = xt[quad::kVy * s], vz = xt[quad::kVz * s];
  const float v2 = __fadd_rn(__fadd_rn(__fmul_rn(vx, vx), __fmul_rn(vy, vy)), __fmul_rn(vz, vz));
  const float c2 = (v2 > P.v_max_sq || cos_abs_below_rn(xt[quad::kPhi * s], P.acos_min_cos) ||
                    cos_abs_below_rn(xt[quad::kTheta * s], P.acos_min_cos) || z > P.ceiling)
                       ? 1.f
                       : 0.f;
  const bool finite = fabsf(acc) <= 3.4e38f;
  const float part = finite ? __fadd_rn(acc, __fmul_rn(c2, P.w_limits)) : P.w_collision + P.w_limits;
  const float ground = z < P.ground_height ? 1.f : 0.f;
  float o;
  if (!finite) {
    o = part;
  } else if (!st.use_map) {
    o = __fadd_rn(part, __fmul_rn(P.w_collision, ground));
  } else {
    float c, p;
    map_terms(b.map, P, st.collision_radius, xt[quad::kX * s], xt[quad::kY * s], z, &c, &p);
    const float c1 = ground != 0.f ? 1.f : c;
    o = __fadd_rn(__fadd_rn(part, __fmul_rn(P.w_collision, c1)), p);
  }
  out[static_cast<long long>(t) * s + k] += weight * static_cast<double>(o);
}

}  // namespace

class NavigationCuda final : public CostCuda {
 public:
  explicit NavigationCuda(const QuadrotorNavigationCost* c) : c_(c) {}
  ~NavigationCuda() override {
    if (d_params_) cudaFree(d_params_);
    if (h_params_) cudaFreeHost(h_params_);
  }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (b.nx != quad::kStateDim) {
      *error = "quadrotor_navigation needs the 12-element quadrotor state";
      return false;
    }
    if (c_->map_ && !b.map.cells) {
      *error = "the cost reads a map but the optimizer has no device copy of it (PipelinePlugins::map is null)";
      return false;
    }
    if (!d_params_) {
      cudaError_t e = cudaMalloc(&d_params_, sizeof(quad::NavCostParams));
      if (e == cudaSuccess) e = cudaMallocHost(&h_params_, sizeof(quad::NavCostParams));
      if (e != cudaSuccess) {
        *error = std::string("allocating the cost tables: ") + cudaGetErrorString(e);
        return false;
      }
    }
    before_replay(nullptr);
    return true;
  }
  void before_replay(CudaStream) override { std::memcpy(h_params_, &c_->nav_, sizeof(quad::NavCostParams)); }
  void enqueue_refresh(CudaStream stream) override {
    cudaMemcpyAsync(d_params_, h_params_, sizeof(quad::NavCostParams), cudaMemcpyHostToDevice,
                    static_cast<cudaStream_t>(stream));
  }
  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out,
                    double* terminal, CudaStream stream) override {
    (void)v;
    NavStatic st{};
    st.use_map = c_->map_ ? 1 : 0;
    st.collision_radius = static_cast<float>(c_->collision_radius_);
    st.terminal_weight = static_cast<float>(c_->terminal_weight_);
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    navigation_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, st, d_params_, x, weight, out,
                                                                               terminal);
  }

 private:
  const QuadrotorNavigationCost* c_;
  quad::NavCostParams* d_params_ = nullptr;
  quad::NavCostParams* h_params_ = nullptr;
};

CostCuda* QuadrotorNavigationCost::cuda() {
  if (!cuda_) cuda_ = std::make_unique<NavigationCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
