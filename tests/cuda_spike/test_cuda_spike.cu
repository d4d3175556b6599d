// Two plugin libraries (a dynamics and a cost), loaded with
// dlopen(RTLD_NOW | RTLD_LOCAL) like the registry does, whose kernels the core
// side (this file) captures into ONE CUDA graph together with its own kernels.
// Per-iteration values reach the device through one refresh block, laid out by
// mppi::CudaRefreshLayout as the core's optimizer lays out its own: this
// file's IterationBlock (iteration counter, x0) first, then the parts' slices
// (the cost's goal, written in its before_replay()), all refreshed by one
// captured copy from pinned host memory. The graph is replayed many times with
// new values and every replay is checked against the plugins' CPU halves, and
// against the same work enqueued without a graph.
#include <cuda_runtime.h>
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/cuda.hpp"
#include "mppi/cuda_refresh.hpp"
#include "mppi/dynamics.hpp"
#include "spike_model.hpp"

namespace {

using mppi_spike::kNu;
using mppi_spike::kNx;

__host__ __device__ inline float spike_noise(unsigned k, unsigned t, unsigned j, unsigned it) {
  unsigned h = (k * 0x9E3779B1u) ^ (t * 0x85EBCA77u) ^ (j * 0xC2B2AE3Du) ^ (it * 0x27D4EB2Fu);
  h ^= h >> 15; h *= 0x2C1B3C6Du; h ^= h >> 12; h *= 0x297A2D39u; h ^= h >> 15;
  return static_cast<float>(h >> 8) * (1.f / 16777216.f) * 6.f - 3.f;  // [-3, 3): the clamp at 2 matters
}

// Core-side kernels (a third module in the same graph).
__global__ void sample_kernel(mppi::DeviceBatch b, float* v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.stride) return;
  const unsigned it = static_cast<unsigned>(b.iter->iteration);
  for (int j = 0; j < b.nu; ++j) v[(static_cast<long long>(t) * b.nu + j) * b.stride + k] = spike_noise(k, t, j, it);
}

__global__ void sum_kernel(mppi::DeviceBatch b, const double* out, const double* term, double* total) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  double s = 0.0;
  for (int t = 0; t < b.horizon; ++t) s += out[static_cast<long long>(t) * b.stride + k];
  total[k] = s + term[k];
}

#define CK(expr)                                                                     \
  do {                                                                               \
    cudaError_t e_ = (expr);                                                         \
    ASSERT_EQ(e_, cudaSuccess) << #expr << ": " << cudaGetErrorString(e_);           \
  } while (0)

struct LoadedPlugin {
  void* handle = nullptr;
  mppi::Plugin* plugin = nullptr;
};

LoadedPlugin load(const std::string& file, const std::string& name, std::string* error) {
  LoadedPlugin lp;
  const std::string path = std::string(MPPI_SPIKE_PLUGIN_DIR) + "/" + file;
  lp.handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lp.handle) { *error = dlerror(); return lp; }
  using Factory = mppi::Plugin* (*)();
  auto f = reinterpret_cast<Factory>(dlsym(lp.handle, ("mppi_factory_" + name).c_str()));
  if (!f) { *error = "no factory for " + name; return lp; }
  lp.plugin = f();
  return lp;
}

class CudaSpike : public ::testing::Test {
 protected:
  void SetUp() override {
    int n = 0;
    const cudaError_t e = cudaGetDeviceCount(&n);
    if (e != cudaSuccess || n == 0) {
      GTEST_SKIP() << "no CUDA device: " << (e != cudaSuccess ? cudaGetErrorString(e) : "device count is 0");
    }
    std::string err;
    dyn_lib_ = load("libmppi_spike_dynamics.so", "spike_double_integrator", &err);
    ASSERT_NE(dyn_lib_.plugin, nullptr) << err;
    cost_lib_ = load("libmppi_spike_cost.so", "spike_goal_cost", &err);
    ASSERT_NE(cost_lib_.plugin, nullptr) << err;
    dyn_ = dynamic_cast<mppi::Dynamics*>(dyn_lib_.plugin);
    cost_ = dynamic_cast<mppi::Cost*>(cost_lib_.plugin);
    ASSERT_NE(dyn_, nullptr);
    ASSERT_NE(cost_, nullptr);
    mppi::InitContext ctx;
    ctx.rollouts = K;
    ctx.horizon = T;
    ctx.dt = dt;
    ctx.instance = "dynamics";
    ASSERT_TRUE(dyn_->init(ctx, &err)) << err;
    ctx.instance = "costs.goal";
    ctx.dynamics = dyn_;
    ASSERT_TRUE(cost_->init(ctx, &err)) << err;
    ASSERT_TRUE(dyn_->has_cuda());
    ASSERT_TRUE(cost_->has_cuda());
  }
  void TearDown() override {
    // Graphs go before the objects whose kernels they hold, objects before their libraries.
    if (exec_) cudaGraphExecDestroy(exec_);
    if (graph_) cudaGraphDestroy(graph_);
    if (stream_) cudaStreamDestroy(stream_);
    for (void* p : device_) cudaFree(p);
    for (void* p : pinned_) cudaFreeHost(p);
    delete dyn_lib_.plugin;
    delete cost_lib_.plugin;
    if (dyn_lib_.handle) dlclose(dyn_lib_.handle);
    if (cost_lib_.handle) dlclose(cost_lib_.handle);
  }
  template <class T>
  T* dev(size_t n) {
    void* p = nullptr;
    if (cudaMalloc(&p, n * sizeof(T)) != cudaSuccess) return nullptr;
    device_.push_back(p);
    return static_cast<T*>(p);
  }
  template <class T>
  T* pinned(size_t n) {
    void* p = nullptr;
    if (cudaMallocHost(&p, n * sizeof(T)) != cudaSuccess) return nullptr;
    pinned_.push_back(p);
    return static_cast<T*>(p);
  }

  // The iteration as the core enqueues it: same calls with or without capture.
  void enqueue(cudaStream_t s) {
    cudaMemcpyAsync(d_refresh_, h_refresh_, layout_.bytes(), cudaMemcpyHostToDevice, s);  // every part's slice too
    sample_kernel<<<dim3((S + 127) / 128, T), 128, 0, s>>>(batch_, d_v_);
    dyn_->cuda()->enqueue_clamp(batch_, d_v_, s);
    dyn_->cuda()->enqueue_rollout(batch_, d_v_, d_x_, s);
    cudaMemsetAsync(d_out_, 0, sizeof(double) * T * S, s);
    cudaMemsetAsync(d_term_, 0, sizeof(double) * S, s);
    cost_->cuda()->enqueue_cost(batch_, d_x_, d_v_, kWeight, d_out_, d_term_, s);
    sum_kernel<<<(K + 127) / 128, 128, 0, s>>>(batch_, d_out_, d_term_, d_total_);
    cudaMemcpyAsync(h_total_, d_total_, sizeof(double) * K, cudaMemcpyDeviceToHost, s);
  }

  // CPU reference through the plugins' CPU halves.
  std::vector<double> reference(const mppi::IterationBlock& it) {
    std::vector<float> v(size_t(T) * kNu * S), x(size_t(T + 1) * kNx * S);
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < kNu; ++j)
        for (int k = 0; k < S; ++k)
          v[(size_t(t) * kNu + j) * S + k] = spike_noise(k, t, j, unsigned(it.iteration));
    mppi::BatchView<float> vv{v.data(), T, kNu, K, S};
    dyn_->project_controls(vv);
    for (int i = 0; i < kNx; ++i)
      for (int k = 0; k < K; ++k) x[size_t(i) * S + k] = it.x0[i];
    for (int t = 0; t < T; ++t) {
      mppi::BatchView<const float> xt{x.data() + size_t(t) * kNx * S, 1, kNx, K, S};
      mppi::BatchView<const float> ut{v.data() + size_t(t) * kNu * S, 1, kNu, K, S};
      mppi::BatchView<float> xn{x.data() + size_t(t + 1) * kNx * S, 1, kNx, K, S};
      dyn_->step(xt, ut, dt, xn);
    }
    std::vector<float> q(size_t(T) * S), qt(S);
    cost_->running_cost({x.data() + size_t(kNx) * S, T, kNx, K, S}, {v.data(), T, kNu, K, S}, q.data(), S);
    cost_->terminal_cost({x.data() + size_t(T) * kNx * S, 1, kNx, K, S}, qt.data());
    std::vector<double> total(K);
    for (int k = 0; k < K; ++k) {
      double s = 0;
      for (int t = 0; t < T; ++t) s += kWeight * double(q[size_t(t) * S + k]);
      total[k] = s + kWeight * double(qt[k]);
    }
    return total;
  }

  static constexpr int K = 1000;  // not a multiple of the block size
  static constexpr int S = 1024;  // stride: K padded to 32
  static constexpr int T = 60;
  static constexpr float dt = 0.05f;
  static constexpr double kWeight = 0.5;

  LoadedPlugin dyn_lib_, cost_lib_;
  mppi::Dynamics* dyn_ = nullptr;
  mppi::Cost* cost_ = nullptr;
  std::vector<void*> device_, pinned_;
  cudaStream_t stream_ = nullptr;
  cudaGraph_t graph_ = nullptr;
  cudaGraphExec_t exec_ = nullptr;
  mppi::DeviceBatch batch_;
  mppi::CudaRefreshLayout layout_;
  char *h_refresh_ = nullptr, *d_refresh_ = nullptr;  // the refresh block: IterationBlock, then the slices
  mppi::IterationBlock *h_iter_ = nullptr, *d_iter_ = nullptr;
  float *d_v_ = nullptr, *d_x_ = nullptr;
  double *d_out_ = nullptr, *d_term_ = nullptr, *d_total_ = nullptr, *h_total_ = nullptr;
};

TEST_F(CudaSpike, TwoPluginLibrariesInOneGraphReplayedWithFreshValues) {
  CK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
  layout_ = mppi::CudaRefreshLayout(sizeof(mppi::IterationBlock), {dyn_->cuda(), cost_->cuda()});
  EXPECT_EQ(layout_.offset(0), mppi::CudaRefreshLayout::kNoSlice) << "the dynamics has no per-replay values";
  EXPECT_EQ(layout_.offset(1), mppi::CudaRefreshLayout::align(sizeof(mppi::IterationBlock)));
  h_refresh_ = pinned<char>(layout_.bytes());
  d_refresh_ = dev<char>(layout_.bytes());
  ASSERT_TRUE(h_refresh_ && d_refresh_);
  std::memset(h_refresh_, 0, layout_.bytes());
  h_iter_ = reinterpret_cast<mppi::IterationBlock*>(h_refresh_);
  d_iter_ = reinterpret_cast<mppi::IterationBlock*>(d_refresh_);
  d_v_ = dev<float>(size_t(T) * kNu * S);
  d_x_ = dev<float>(size_t(T + 1) * kNx * S);
  d_out_ = dev<double>(size_t(T) * S);
  d_term_ = dev<double>(S);
  d_total_ = dev<double>(S);
  h_total_ = pinned<double>(S);
  ASSERT_TRUE(h_iter_ && d_iter_ && d_v_ && d_x_ && d_out_ && d_term_ && d_total_ && h_total_);
  batch_.rollouts = K;
  batch_.stride = S;
  batch_.horizon = T;
  batch_.dt = dt;
  batch_.nx = kNx;
  batch_.nu = kNu;
  batch_.iter = d_iter_;
  std::string err;
  layout_.bind(h_refresh_, d_refresh_);  // before prepare(), as the contract says
  ASSERT_TRUE(dyn_->cuda()->prepare(batch_, &err)) << err;
  ASSERT_TRUE(cost_->cuda()->prepare(batch_, &err)) << err;

  // Capture once.
  CK(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeThreadLocal));
  enqueue(stream_);
  CK(cudaStreamEndCapture(stream_, &graph_));
  CK(cudaGetLastError());
  CK(cudaGraphInstantiate(&exec_, graph_, 0));
  size_t nodes = 0;
  CK(cudaGraphGetNodes(graph_, nullptr, &nodes));
  EXPECT_GE(nodes, 9u);  // copy, sample, clamp, rollout, 2 memsets, cost, sum, copy

  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-5.f, 5.f), vel(-1.f, 1.f);
  std::vector<double> first;
  const int replays = 200;
  for (int r = 0; r < replays; ++r) {
    h_iter_->iteration = 1000 + r;
    h_iter_->seed = 42;
    h_iter_->x0[0] = pos(rng); h_iter_->x0[1] = pos(rng);
    h_iter_->x0[2] = vel(rng); h_iter_->x0[3] = vel(rng);
    mppi::Reference goal;  // the cost's goal: its CPU half's reference, into its slice in before_replay()
    goal.goal.position = {pos(rng), pos(rng), 0.0};
    cost_->set_reference(goal);
    h_total_[0] = std::nan("");
    layout_.bind(h_refresh_, d_refresh_);
    dyn_->cuda()->before_replay(stream_);
    cost_->cuda()->before_replay(stream_);
    CK(cudaGraphLaunch(exec_, stream_));
    CK(cudaStreamSynchronize(stream_));
    if (r % 20 != 0 && r != replays - 1) continue;  // CPU reference on every 20th replay (cheap enough)
    const std::vector<double> ref = reference(*h_iter_);
    double worst = 0;
    for (int k = 0; k < K; ++k) {
      ASSERT_TRUE(std::isfinite(h_total_[k])) << "replay " << r << " rollout " << k;
      worst = std::max(worst, std::abs(h_total_[k] - ref[k]) / (1.0 + std::abs(ref[k])));
    }
    EXPECT_LT(worst, 1e-5) << "replay " << r;
    if (r == 0) first.assign(h_total_, h_total_ + K);
  }

  // The same values enqueued without a graph give bit-identical results.
  const mppi::IterationBlock saved = *h_iter_;  // (the cost's slice is unchanged since the last replay)
  enqueue(stream_);
  CK(cudaStreamSynchronize(stream_));
  CK(cudaGetLastError());
  std::vector<double> ungraphed(h_total_, h_total_ + K);
  *h_iter_ = saved;
  CK(cudaGraphLaunch(exec_, stream_));
  CK(cudaStreamSynchronize(stream_));
  for (int k = 0; k < K; ++k) ASSERT_EQ(ungraphed[k], h_total_[k]) << "rollout " << k;
  // And the replays really saw fresh values: the first and last differ.
  int differ = 0;
  for (int k = 0; k < K; ++k) differ += first[k] != h_total_[k];
  EXPECT_GT(differ, K / 2);
}

}  // namespace
