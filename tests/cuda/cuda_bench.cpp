// cuda_bench - GPU timing sweep of the paper's quadrotor problem (quadrotor
// dynamics, quadrotor_navigation cost on a 40 x 40 x 43 voxel map, Gaussian
// noise, Savitzky-Golay 51/3), K x T, through the same Optimizer interface
// the executive uses.
//   full iteration: host wall clock around iterate() (state on the host to the
//                   command on the host: copies and synchronisation included),
//                   median / p10 / p90 of many replays after warm-up;
//   stages:         CUDA events captured into the graph (controller.cuda_stage_events),
//                   medians, from a second optimizer (events cost a little).
// Also measures two floors on the card: device-to-device copy bandwidth and
// the round trip of a one-kernel graph (launch + sync).
//   cuda_bench [--rollouts 256,2700,...] [--horizons 50,150,...] [--reps N]
//              [--warmup N] [--json FILE] [--cpu-baseline] [--fusion auto|on|off]
//              [--no-presample] [--no-graph]
// --no-presample and --no-graph set controller.cuda_presample and
// controller.cuda_graph to false (noise drawn in the chain; no graph).
#include <cuda_runtime.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/registry.hpp"
#include "mppi/voxel_grid.hpp"
#include "cuda_test_util.hpp"

using namespace mppi;
using Clock = std::chrono::steady_clock;
using mppi_cuda_test::exe_dir;
using mppi_cuda_test::Pipeline;

namespace {

Registry* g_reg = nullptr;

// The paper's quadrotor problem on a 40 x 40 x 43 voxel forest (vertical cylinders on a 4 m grid).
Pipeline make_pipeline(int K, int T) {
  GridGeometry g;
  g.size = {40, 40, 43};
  g.resolution = {1.0, 1.0, 0.2};
  g.origin = {0, 0, 0};
  auto map = std::make_unique<VoxelGrid>(g, Cell::kFree);
  for (int ix = 2; ix < 40; ix += 4)  // vertical cylinders on a 4 m grid
    for (int iy = 2; iy < 40; iy += 4)
      for (int iz = 0; iz < 43; ++iz) map->set(ix, iy, iz, Cell::kOccupied);
  std::string err;
  Pipeline p = mppi_cuda_test::quadrotor_pipeline(*g_reg, K, T, std::move(map), "mirror", &err);
  if (!p.dyn) {
    std::fprintf(stderr, "cuda_bench: %s\n", err.c_str());
    std::exit(2);
  }
  return p;
}

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

__attribute__((noinline)) void empty_graph_floor(double* launch_sync_us, double* copy_gbs) {
  cudaStream_t s;
  cudaStreamCreateWithFlags(&s, cudaStreamNonBlocking);
  // Round trip of a graph holding one tiny device-to-host copy (like the command copy).
  float *d = nullptr, *h = nullptr;
  cudaMalloc(&d, 64);
  cudaMallocHost(&h, 64);
  cudaGraph_t g;
  cudaGraphExec_t e;
  cudaStreamBeginCapture(s, cudaStreamCaptureModeThreadLocal);
  cudaMemsetAsync(d, 0, 64, s);
  cudaMemcpyAsync(h, d, 64, cudaMemcpyDeviceToHost, s);
  cudaStreamEndCapture(s, &g);
  cudaGraphInstantiate(&e, g, 0);
  std::vector<double> t;
  for (int i = 0; i < 2000; ++i) {
    const auto a = Clock::now();
    cudaGraphLaunch(e, s);
    cudaStreamSynchronize(s);
    if (i >= 200) t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - a).count());
  }
  *launch_sync_us = pct(t, 0.5);
  cudaGraphExecDestroy(e);
  cudaGraphDestroy(g);
  cudaFree(d);
  cudaFreeHost(h);
  // Device-to-device copy of 1 GiB: bytes read + written per second.
  const size_t n = size_t(1) << 30;
  void *a = nullptr, *b = nullptr;
  cudaMalloc(&a, n);
  cudaMalloc(&b, n);
  cudaMemset(a, 1, n);
  cudaEvent_t e0, e1;
  cudaEventCreate(&e0);
  cudaEventCreate(&e1);
  std::vector<double> bw;
  for (int i = 0; i < 12; ++i) {
    cudaEventRecord(e0, s);
    cudaMemcpyAsync(b, a, n, cudaMemcpyDeviceToDevice, s);
    cudaEventRecord(e1, s);
    cudaEventSynchronize(e1);
    float ms = 0;
    cudaEventElapsedTime(&ms, e0, e1);
    if (i >= 2) bw.push_back(2.0 * n / (ms * 1e-3) / 1e9);
  }
  *copy_gbs = pct(bw, 0.5);
  cudaFree(a);
  cudaFree(b);
  cudaStreamDestroy(s);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> Ks = {256, 1024, 2700, 8192, 32768, 131072, 524288, 1048576};
  std::vector<int> Ts = {50, 100, 150, 300};
  int reps = 200, warmup = 30;
  bool cpu_baseline = false, presample = true, graph = true;
  std::string json;
  CudaFusion fusion = CudaFusion::kAuto;
  auto fusion_of = [](const std::string& a, CudaFusion* f) {
    for (const auto& c : setting_choices<CudaFusion>())
      if (a == c.name) {
        *f = c.value;
        return true;
      }
    return false;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rollouts" && i + 1 < argc) Ks = parse_list(argv[++i]);
    else if (a == "--horizons" && i + 1 < argc) Ts = parse_list(argv[++i]);
    else if (a == "--reps" && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (a == "--warmup" && i + 1 < argc) warmup = std::atoi(argv[++i]);
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--cpu-baseline") cpu_baseline = true;
    else if (a == "--fusion" && i + 1 < argc && fusion_of(argv[i + 1], &fusion)) ++i;
    else if (a == "--no-presample") presample = false;
    else if (a == "--no-graph") graph = false;
    else {
      std::fprintf(stderr, "usage: cuda_bench [--rollouts K,..] [--horizons T,..] [--reps N] [--warmup N] "
                           "[--json FILE] [--cpu-baseline] [--fusion auto|on|off] [--no-presample] "
                           "[--no-graph]\n");
      return 2;
    }
  }
  RegistryOptions ro;
  ro.plugin_paths = {exe_dir() + "/../../lib/mppi/plugins", exe_dir() + "/../lib/mppi/plugins"};
  ro.use_environment = true;
  Registry reg(ro);
  g_reg = &reg;

  int dev = 0;
  cudaDeviceProp prop{};
  int driver = 0, runtime = 0;
  if (cudaGetDeviceProperties(&prop, dev) != cudaSuccess) {
    std::printf("cuda_bench: no CUDA device\n");
    return 1;
  }
  cudaDriverGetVersion(&driver);
  cudaRuntimeGetVersion(&runtime);
  double floor_us = 0, copy_gbs = 0;
  empty_graph_floor(&floor_us, &copy_gbs);
  std::printf("device: %s, %d SMs, L2 %d MB, driver API %d, runtime %d\n", prop.name, prop.multiProcessorCount,
              prop.l2CacheSize >> 20, driver, runtime);
  std::printf("floors: one-copy graph launch+sync %.1f us; device copy %.0f GB/s (read+write)\n", floor_us,
              copy_gbs);
  FILE* jf = json.empty() ? nullptr : std::fopen(json.c_str(), "w");
  if (jf)
    std::fprintf(jf, "{\"device\":\"%s\",\"sms\":%d,\"driver_api\":%d,\"runtime\":%d,\"graph_roundtrip_us\":%.3f,"
                     "\"copy_gbs\":%.1f,\"runs\":[\n",
                 prop.name, prop.multiProcessorCount, driver, runtime, floor_us, copy_gbs);
  std::printf("controller.cuda_fusion: %s (auto: fused kernels from K = %d)%s%s\n", setting_name(fusion),
              kCudaFusionMinRollouts, presample ? "" : ", cuda_presample: false", graph ? "" : ", cuda_graph: false");
  std::printf("%8s %4s | %9s %9s %9s | %8s %8s %8s %8s %8s | %s\n", "K", "T", "full_ms", "p10", "p90", "sample",
              "rollout", "cost", "update", "smooth", "note");
  bool first = true;
  for (int T : Ts) {
    for (int K : Ks) {
      const int r = std::max(20, std::min(reps, static_cast<int>(4e8 / (double(K) * T))));
      ControllerSettings s;
      s.backend = BackendChoice::kCuda;
      s.rollouts = K;
      s.horizon = T;
      s.lambda = 0.02;
      s.nu = 1000;
      s.seed = 1;
      s.cuda_fusion = fusion;
      s.cuda_presample = presample;
      s.cuda_graph = graph;
      double stage[5] = {0, 0, 0, 0, 0};
      std::vector<double> full;
      std::string note;
      for (int pass = 0; pass < 2; ++pass) {
        s.cuda_stage_events = pass == 1;
        Pipeline p = make_pipeline(K, T);
        std::string err;
        auto opt = Optimizer::create(s, p.plugins(), &err);
        if (!opt) {
          note = err;
          break;
        }
        Reference ref;
        ref.goal.position = {23, 38, 1.5};
        ref.goal.orientation = mppi::Pose::from_yaw({0, 0, 0}, 1.0).orientation;
        opt->set_reference(ref);
        float x0[12] = {1.0f, 1.0f, 1.5f, 0, 0, 0.9f, 0.3f, 0.3f, 0, 0, 0, 0};
        std::vector<double> st[5];
        for (int i = 0; i < warmup + r; ++i) {
          const auto a = Clock::now();
          opt->iterate(x0);
          const double ms = std::chrono::duration<double, std::milli>(Clock::now() - a).count();
          opt->shift();
          x0[0] += 1e-4f;
          if (i < warmup) continue;
          if (pass == 0) {
            full.push_back(ms);
          } else {
            const StageTimes& t = opt->last_times();
            st[0].push_back(t.sample);
            st[1].push_back(t.rollout);
            st[2].push_back(t.cost);
            st[3].push_back(t.update);
            st[4].push_back(t.smooth);
          }
        }
        if (pass == 1)
          for (int i = 0; i < 5; ++i) stage[i] = pct(st[i], 0.5);
        if (pass == 0 && !std::isfinite(opt->diagnostics().min_cost)) note = "non-finite costs";
      }
      if (full.empty()) {
        std::printf("%8d %4d | %s\n", K, T, note.c_str());
        continue;
      }
      const double med = pct(full, 0.5), p10 = pct(full, 0.1), p90 = pct(full, 0.9);
      std::printf("%8d %4d | %9.4f %9.4f %9.4f | %8.4f %8.4f %8.4f %8.4f %8.4f | %d reps\n", K, T, med, p10, p90,
                  stage[0], stage[1], stage[2], stage[3], stage[4], r);
      std::fflush(stdout);
      if (jf) {
        std::fprintf(jf, "%s{\"K\":%d,\"T\":%d,\"reps\":%d,\"full_ms_median\":%.5f,\"full_ms_p10\":%.5f,"
                         "\"full_ms_p90\":%.5f,\"full_ms_min\":%.5f,\"sample_ms\":%.5f,\"rollout_ms\":%.5f,"
                         "\"cost_ms\":%.5f,\"update_ms\":%.5f,\"smooth_ms\":%.5f}",
                     first ? "" : ",\n", K, T, r, med, p10, p90, pct(full, 0.0), stage[0], stage[1], stage[2],
                     stage[3], stage[4]);
        first = false;
      }
    }
  }
  if (jf) {
    std::fprintf(jf, "\n]}\n");
    std::fclose(jf);
  }
  if (cpu_baseline) {
    // The same problem on the CPU backend of this machine, K = 2700, T = 150.
    ControllerSettings s;
    s.backend = BackendChoice::kCpu;
    s.rollouts = 2700;
    s.horizon = 150;
    s.threads = 0;
    Pipeline p = make_pipeline(2700, 150);
    std::string err;
    auto opt = Optimizer::create(s, p.plugins(), &err);
    if (opt) {
      float x0[12] = {1.0f, 1.0f, 1.5f, 0, 0, 0.9f, 0.3f, 0.3f, 0, 0, 0, 0};
      std::vector<double> t;
      for (int i = 0; i < 40; ++i) {
        const auto a = Clock::now();
        opt->iterate(x0);
        if (i >= 5) t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
        opt->shift();
      }
      std::printf("cpu backend (this host, all cores) K=2700 T=150: median %.3f ms\n", pct(t, 0.5));
    }
  }
  return 0;
}
