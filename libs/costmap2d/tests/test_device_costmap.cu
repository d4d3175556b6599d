// The lookup header compiled by nvcc: device lookups equal host lookups.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/costmap2d/device_costmap.hpp"

using namespace mppi::costmap2d;

__global__ void lookup(DeviceCostmapView v, const float* xy, int n, unsigned char* nearest, float* bilinear) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  nearest[i] = cost_at(v, xy[2 * i], xy[2 * i + 1]);
  bilinear[i] = cost_bilinear(v, xy[2 * i], xy[2 * i + 1]);
}

TEST(DeviceCostmap, KernelLookupsEqualHost) {
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess || count == 0) GTEST_SKIP() << "no CUDA device: " << cudaGetErrorString(e);
  CostmapGeometry g;
  g.nx = 33;
  g.ny = 21;
  g.resolution = 0.1;
  g.origin_x = -1.0;
  g.origin_y = 0.5;
  Costmap2D m(g, FREE_SPACE);
  std::mt19937 rng(5);
  for (int y = 0; y < g.ny; ++y)
    for (int x = 0; x < g.nx; ++x) m.set(x, y, static_cast<unsigned char>(rng() % 256));
  m.set_outside(NO_INFORMATION);
  const int n = 4096;
  std::vector<float> xy(2 * n);
  std::uniform_real_distribution<float> ux(-1.5f, 2.8f), uy(0.0f, 3.1f);
  for (int i = 0; i < n; ++i) {
    xy[2 * i] = ux(rng);
    xy[2 * i + 1] = uy(rng);
  }
  unsigned char *d_cells = nullptr, *d_near = nullptr;
  float *d_xy = nullptr, *d_bil = nullptr;
  ASSERT_EQ(cudaMalloc(&d_cells, m.cell_count()), cudaSuccess);
  ASSERT_EQ(cudaMalloc(&d_near, n), cudaSuccess);
  ASSERT_EQ(cudaMalloc(&d_xy, 2 * n * sizeof(float)), cudaSuccess);
  ASSERT_EQ(cudaMalloc(&d_bil, n * sizeof(float)), cudaSuccess);
  cudaMemcpy(d_cells, m.data(), m.cell_count(), cudaMemcpyHostToDevice);
  cudaMemcpy(d_xy, xy.data(), 2 * n * sizeof(float), cudaMemcpyHostToDevice);
  DeviceCostmapView v = m.view();
  const DeviceCostmapView host = v;
  v.cells = d_cells;
  lookup<<<(n + 127) / 128, 128>>>(v, d_xy, n, d_near, d_bil);
  ASSERT_EQ(cudaDeviceSynchronize(), cudaSuccess);
  std::vector<unsigned char> near(n);
  std::vector<float> bil(n);
  cudaMemcpy(near.data(), d_near, n, cudaMemcpyDeviceToHost);
  cudaMemcpy(bil.data(), d_bil, n * sizeof(float), cudaMemcpyDeviceToHost);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(near[i], cost_at(host, xy[2 * i], xy[2 * i + 1])) << i;
    EXPECT_NEAR(bil[i], cost_bilinear(host, xy[2 * i], xy[2 * i + 1]), 1e-3f) << i;
  }
  cudaFree(d_cells);
  cudaFree(d_near);
  cudaFree(d_xy);
  cudaFree(d_bil);
}
