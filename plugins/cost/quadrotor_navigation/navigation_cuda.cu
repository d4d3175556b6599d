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

constexpr float kPiF = 3.14159265358979323846f;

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

__device__ __forceinline__ float goal_term(const quad::NavCostParams& P, const NavStatic& st, const float* xt,
                                           long long s) {
  // Non-zero weights in ascending index: the CPU's active list, read at replay
  // time (the slow/fast switch may change which entries are active).
  (void)st;
  float acc = 0.f;
  for (int i = 0; i < quad::kStateDim; ++i) {
    if (P.q[i] == 0.f) continue;
    const float d0 = __fsub_rn(xt[i * s], P.x_des[i]);
    float d = d0;
    if (i == quad::kPsi) {
      const float two_pi = 2.f * kPiF;
      const float y = fminf(fmaxf(__fdiv_rn(__fadd_rn(d0, kPiF), two_pi), -1e6f), 1e6f);
      const int ti = static_cast<int>(y);
      const float fl = static_cast<float>(ti) - (y < static_cast<float>(ti) ? 1.f : 0.f);
      d = __fsub_rn(d0, __fmul_rn(two_pi, fl));
      d = d <= -kPiF ? __fadd_rn(d, two_pi) : d;
    }
    acc = __fadd_rn(acc, __fmul_rn(__fmul_rn(P.q[i], d), d));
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
  const float cph = cosf(xt[quad::kPhi * s]), cth = cosf(xt[quad::kTheta * s]);
  const float v2 = __fadd_rn(__fadd_rn(__fmul_rn(vx, vx), __fmul_rn(vy, vy)), __fmul_rn(vz, vz));
  const float c2 = (v2 > P.v_max_sq || fabsf(cph) < P.min_cos || fabsf(cth) < P.min_cos || z > P.ceiling) ? 1.f : 0.f;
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
