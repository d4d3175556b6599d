// CPU/GPU parity of the `obstacles` cost (point and footprint costs, collisions,
// cost_power 1 and 2, K not a multiple of the block size) and the device
// costmap's incremental upload: after map changes, before_replay() copies the
// changed rows and the device scores equal the CPU's on the new map. Skips
// without a CUDA device.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/cuda_device.hpp"
#include "mppi/cuda.hpp"
#include "mppi/cuda_refresh.hpp"
#include "obstacles_test_util.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using obstacles_test::Batch;
using obstacles_test::flat_map;
using obstacles_test::make_cost;
using obstacles_test::Params;
using obstacles_test::PlanarModel;

template <class T>
struct DeviceBuffer {
  T* p = nullptr;
  explicit DeviceBuffer(std::size_t n) {
    EXPECT_EQ(cudaMalloc(&p, std::max<std::size_t>(n, 1) * sizeof(T)), cudaSuccess);
  }
  ~DeviceBuffer() { cudaFree(p); }
};

// Drives the cost's device half without the optimizer (prepare once, then
// before_replay + refresh copy + enqueue_cost per replay, on one stream).
class DeviceDriver {
 public:
  DeviceDriver(Cost& c, int K, int T, int nx) : c_(c), K_(K), T_(T), nx_(nx), stride_(K + 5) {
    g_ = c.cuda();
    EXPECT_NE(g_, nullptr);
    layout_ = CudaRefreshLayout(0, {g_});
    EXPECT_EQ(cudaMallocHost(&host_, layout_.bytes()), cudaSuccess);
    EXPECT_EQ(cudaMalloc(&dev_, layout_.bytes()), cudaSuccess);
    EXPECT_EQ(cudaStreamCreate(&stream_), cudaSuccess);
    EXPECT_EQ(cudaMalloc(&iter_, sizeof(IterationBlock)), cudaSuccess);
    IterationBlock it{};
    EXPECT_EQ(cudaMemcpy(iter_, &it, sizeof it, cudaMemcpyHostToDevice), cudaSuccess);
    db_.rollouts = K;
    db_.stride = stride_;
    db_.horizon = T;
    db_.dt = 0.1f;
    db_.nx = nx;
    db_.nu = 2;
    db_.iter = iter_;
    layout_.bind(host_, dev_);
    std::string err;
    prepared_ = g_->prepare(db_, &err);
    EXPECT_TRUE(prepared_) << err;
  }
  ~DeviceDriver() {
    cudaFreeHost(host_);
    cudaFree(dev_);
    cudaFree(iter_);
    cudaStreamDestroy(stream_);
  }
  bool ok() const { return prepared_; }

  /// Per-step costs times `weight` (T x K) for the batch's states.
  std::vector<double> run(const Batch& b, double weight) {
    std::vector<float> hx(static_cast<std::size_t>(T_ + 1) * nx_ * stride_, 0.f);
    for (int t = 0; t < T_; ++t)
      for (int i = 0; i < nx_; ++i)
        for (int k = 0; k < K_; ++k)
          hx[(static_cast<std::size_t>(t + 1) * nx_ + i) * stride_ + k] =
              b.x[(static_cast<std::size_t>(t) * nx_ + i) * K_ + k];
    DeviceBuffer<float> dx(hx.size()), dv(static_cast<std::size_t>(T_) * 2 * stride_);
    DeviceBuffer<double> dout(static_cast<std::size_t>(T_) * stride_), dterm(stride_);
    EXPECT_EQ(cudaMemcpy(dx.p, hx.data(), hx.size() * sizeof(float), cudaMemcpyHostToDevice), cudaSuccess);
    EXPECT_EQ(cudaMemset(dout.p, 0, static_cast<std::size_t>(T_) * stride_ * sizeof(double)), cudaSuccess);
    layout_.bind(host_, dev_);
    g_->before_replay(stream_);
    cudaMemcpyAsync(dev_, host_, layout_.bytes(), cudaMemcpyHostToDevice, stream_);
    g_->enqueue_cost(db_, dx.p, dv.p, weight, dout.p, dterm.p, stream_);
    EXPECT_EQ(cudaStreamSynchronize(stream_), cudaSuccess);
    std::vector<double> all(static_cast<std::size_t>(T_) * stride_), r(static_cast<std::size_t>(T_) * K_);
    EXPECT_EQ(cudaMemcpy(all.data(), dout.p, all.size() * sizeof(double), cudaMemcpyDeviceToHost), cudaSuccess);
    for (int t = 0; t < T_; ++t)
      for (int k = 0; k < K_; ++k)
        r[static_cast<std::size_t>(t) * K_ + k] = all[static_cast<std::size_t>(t) * stride_ + k];
    return r;
  }

 private:
  Cost& c_;
  CostCuda* g_ = nullptr;
  int K_, T_, nx_, stride_;
  CudaRefreshLayout layout_;
  void* host_ = nullptr;
  void* dev_ = nullptr;
  IterationBlock* iter_ = nullptr;
  cudaStream_t stream_ = nullptr;
  DeviceBatch db_;
  bool prepared_ = false;
};

// Random rollouts wandering over the map (some off it), headings random.
Batch random_batch(int T, int K, unsigned seed, float extent) {
  Batch b(T, K);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-0.2f, extent + 0.2f), step(-0.05f, 0.05f), yaw(-3.2f, 3.2f);
  for (int k = 0; k < K; ++k) {
    float x = pos(rng), y = pos(rng), h = yaw(rng);
    for (int t = 0; t < T; ++t) {
      x += step(rng);
      y += step(rng);
      h += step(rng);
      b.pose(t, k, x, y, h);
    }
  }
  return b;
}

void expect_parity(const Cost& c, DeviceDriver& d, const Batch& b, const std::string& what) {
  const double weight = 1.5;
  std::vector<float> cpu(static_cast<std::size_t>(b.T) * b.lanes);
  c.running_cost(b.xv(), b.uv(), cpu.data(), b.lanes);
  const std::vector<double> gpu = d.run(b, weight);
  int nonzero = 0, collisions = 0;
  for (std::size_t i = 0; i < cpu.size(); ++i) {
    const double want = weight * static_cast<double>(cpu[i]);
    ASSERT_NEAR(gpu[i], want, 1e-5 * std::max(1.0, std::abs(want))) << what << " at " << i;
    nonzero += cpu[i] != 0.f;
    collisions += cpu[i] >= 100.f;
  }
  EXPECT_GT(nonzero, 20) << what;
  EXPECT_GT(collisions, 0) << what;
}

struct CudaSetup {
  PlanarModel model;
  VoxelGrid map = flat_map(50, 40, 0.1);
  Reference ref;
  InitContext ctx;
  CudaSetup() {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> ix(0, 49), iy(0, 39);
    for (int i = 0; i < 25; ++i) map.set(ix(rng), iy(rng), 0, Cell::kOccupied);
    ref.goal = Pose::from_yaw({2.5, 2.0, 0.0}, 0.0);
    ctx.dynamics = &model;
    ctx.map = &map;
    ctx.horizon = 30;
    ctx.reference = &ref;
  }
};

TEST(ObstaclesCostCuda, DeviceScoresEqualTheCpusPointAndFootprintPowerOneAndTwo) {
  REQUIRE_DEVICE();
  for (int fp = 0; fp < 2; ++fp)
    for (int power = 1; power <= 2; ++power) {
      CudaSetup s;
      Params p = {{"inflation_radius", 0.4},  {"cost_scaling_factor", 4.0},        {"repulsion_weight", 1.5},
                  {"trajectory_weight", 3.0}, {"cost_power", std::int64_t{power}}, {"near_goal_distance", 0.8}};
      if (fp) {
        p["consider_footprint"] = true;
        p["footprint"] = Matrix{{0.2, 0.1}, {0.2, -0.1}, {-0.15, -0.1}, {-0.15, 0.1}};
      }
      std::string err;
      auto c = make_cost(p, s.ctx, &err);
      ASSERT_TRUE(c) << err;
      const int K = 333;
      DeviceDriver d(*c, K, 30, 3);
      ASSERT_TRUE(d.ok());
      expect_parity(*c, d, random_batch(30, K, 11 + fp * 2 + power, 5.0f),
                    "footprint " + std::to_string(fp) + " power " + std::to_string(power));
    }
}

TEST(ObstaclesCostCuda, CostCriticDeviceScoresEqualTheCpus) {
  REQUIRE_DEVICE();
  for (int fp = 0; fp < 2; ++fp) {
    CudaSetup s;
    auto c = std::make_unique<CostCriticCost>();
    ParameterDeclarer d;
    c->declare_parameters(d);
    for (const auto& sp : d.specs())
      if (!sp->required) sp->assign(sp->default_value);
    Params p = {{"inflation_radius", 0.4},
                {"cost_scaling_factor", 4.0},
                {"near_collision_cost", 180.0},
                {"trajectory_point_step", std::int64_t{3}},
                {"cost_power", std::int64_t{2}}};
    if (fp) {
      p["consider_footprint"] = true;
      p["footprint"] = Matrix{{0.2, 0.1}, {0.2, -0.1}, {-0.15, -0.1}, {-0.15, 0.1}};
    }
    for (const auto& [k, v] : p) d.find(k)->assign(v);
    std::string err;
    s.ctx.instance = "costs.cost";
    ASSERT_TRUE(c->init(s.ctx, &err)) << err;
    const int K = 300;
    DeviceDriver dd(*c, K, 30, 3);
    ASSERT_TRUE(dd.ok());
    expect_parity(*c, dd, random_batch(30, K, 21 + fp, 5.0f), "cost_critic footprint " + std::to_string(fp));
  }
}

TEST(ObstaclesCostCuda, MapChangesReachTheDeviceAsChangedRowsAndScoresFollow) {
  REQUIRE_DEVICE();
  CudaSetup s;
  std::string err;
  auto c =
      make_cost({{"inflation_radius", 0.3}, {"cost_scaling_factor", 5.0}, {"trajectory_weight", 2.0}}, s.ctx, &err);
  ASSERT_TRUE(c) << err;
  const int K = 200;
  DeviceDriver d(*c, K, 30, 3);
  ASSERT_TRUE(d.ok());
  const Batch b = random_batch(30, K, 5, 5.0f);
  expect_parity(*c, d, b, "initial map");
  EXPECT_TRUE(c->costmap().dirty_windows().empty()) << "the upload clears the changed windows";
  // A wall across the middle, then a cell cleared: each time the CPU path and the device agree.
  for (int ix = 5; ix < 45; ++ix) s.map.set(ix, 20, 0, Cell::kOccupied);
  s.map.clear_changes();  // as the core's own device upload does
  c->set_reference(s.ref);
  EXPECT_FALSE(c->costmap().all_dirty());
  EXPECT_FALSE(c->costmap().dirty_windows().empty());
  expect_parity(*c, d, b, "wall added");
  s.map.set(25, 20, 0, Cell::kFree);
  c->set_reference(s.ref);
  expect_parity(*c, d, b, "cell cleared");
}

}  // namespace
