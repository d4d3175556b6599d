// sampler_test_util.hpp - what the sampler plugins' tests share: drawing a
// batch on the CPU (whole, or block by block as the optimizer does), simple
// moments, a sampler's YAML parameters applied the way the pipeline applies
// them (errors with file:line:col), and, built with CUDA, the same batch drawn
// by the sampler's device half.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/plugin.hpp"
#include "mppi/sampler.hpp"

#ifdef MPPI_PLUGIN_HAS_CUDA
#include <cuda_runtime.h>

#include "mppi/cuda.hpp"
#endif

namespace mppi_test {

/// eps (T x nu x stride, stride = K rounded up to 32) for rollouts 0..K-1 in one call.
inline std::vector<float> draw(const mppi::Sampler& s, std::uint64_t seed, std::uint64_t iteration, int K, int T,
                               int nu, const float* nominal = nullptr) {
  const int S = (K + 31) / 32 * 32;
  std::vector<float> eps(static_cast<std::size_t>(T) * nu * S, 0.f);
  mppi::NoiseKey key{seed, iteration, 0};
  key.nominal = nominal;
  s.sample(key, mppi::BatchView<float>{eps.data(), T, nu, K, S});
  return eps;
}

/// The same batch drawn in blocks of 32 rollouts (the CPU optimizer's calls), laid out as draw()'s.
inline std::vector<float> draw_in_blocks(const mppi::Sampler& s, std::uint64_t seed, std::uint64_t iteration, int K,
                                         int T, int nu, const float* nominal = nullptr) {
  const int S = (K + 31) / 32 * 32;
  std::vector<float> eps(static_cast<std::size_t>(T) * nu * S, 0.f), blk(static_cast<std::size_t>(T) * nu * 32);
  for (int b = 0; b * 32 < K; ++b) {
    const int lanes = K - b * 32 < 32 ? K - b * 32 : 32;
    mppi::NoiseKey key{seed, iteration, b * 32};
    key.nominal = nominal;
    s.sample(key, mppi::BatchView<float>{blk.data(), T, nu, lanes, 32});
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int l = 0; l < lanes; ++l)
          eps[(static_cast<std::size_t>(t) * nu + j) * S + b * 32 + l] = blk[(static_cast<std::size_t>(t) * nu + j) * 32 + l];
  }
  return eps;
}

inline float at(const std::vector<float>& eps, int K, int nu, int t, int j, int k) {
  const int S = (K + 31) / 32 * 32;
  return eps[(static_cast<std::size_t>(t) * nu + j) * S + k];
}

struct Moments {
  double mean = 0, var = 0;
};
/// Mean and variance of element (t, j) over rollouts [k0, k1).
inline Moments moments(const std::vector<float>& eps, int K, int nu, int t, int j, int k0, int k1) {
  double s = 0, s2 = 0;
  for (int k = k0; k < k1; ++k) {
    const double v = at(eps, K, nu, t, j, k);
    s += v;
    s2 += v * v;
  }
  const double n = k1 - k0;
  Moments m;
  m.mean = s / n;
  m.var = s2 / n - m.mean * m.mean;
  return m;
}

/// Declares `plugin`'s parameters and applies the `sampler:` section of a
/// pipeline text (file name "samplers.yaml"); "" when accepted, else the
/// one-line error (a ConfigError's what(), with file:line:col).
inline std::string apply_yaml(mppi::Plugin& plugin, const std::string& sampler_section) {
  const std::string text = "sampler:\n" + sampler_section + "dynamics: {plugin: d}\ncosts: [{plugin: c}]\n";
  try {
    const mppi::InstanceConfig inst = mppi::parse_pipeline(text, "samplers.yaml").sampler;
    mppi::ParameterDeclarer d;
    plugin.declare_parameters(d);
    mppi::apply_parameters(inst, d);
  } catch (const mppi::ConfigError& e) {
    return e.what();
  }
  return "";
}

/// apply_yaml() and then init() with K rollouts and T steps; "" or the one-line error.
inline std::string configure_yaml(mppi::Plugin& plugin, const std::string& sampler_section, int K = 64, int T = 16) {
  std::string e = apply_yaml(plugin, sampler_section);
  if (!e.empty()) return e;
  mppi::InitContext ctx;
  ctx.instance = "sampler";
  ctx.rollouts = K;
  ctx.horizon = T;
  if (!plugin.init(ctx, &e)) return e;
  return "";
}

#ifdef MPPI_PLUGIN_HAS_CUDA
/// "" when a CUDA device is usable, else why not.
inline std::string cuda_device_problem() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) return cudaGetErrorString(e);
  if (n == 0) return "no device found";
  return "";
}

/// The batch draw() makes, drawn by the sampler's device half (enqueue_sample,
/// or enqueue_sample_perturbed with `u` (T x nu) when `perturbed`). Empty with
/// *error set on failure.
inline std::vector<float> draw_cuda(mppi::Sampler& s, std::uint64_t seed, std::uint64_t iteration, int K, int T,
                                    int nu, std::string* error, bool perturbed = false,
                                    const std::vector<float>& u = {}, bool nominal_rollout = false) {
  const int S = (K + 31) / 32 * 32;
  std::vector<float> out(static_cast<std::size_t>(T) * nu * S, -7.f);
  mppi::SamplerCuda* c = s.cuda();
  if (!c) {
    *error = "the sampler has no device half";
    return {};
  }
  mppi::IterationBlock it{};
  it.seed = seed;
  it.iteration = iteration;
  mppi::IterationBlock* d_it = nullptr;
  float* d_eps = nullptr;
  float* d_u = nullptr;
  cudaMalloc(&d_it, sizeof it);
  cudaMalloc(&d_eps, sizeof(float) * out.size());
  cudaMemcpy(d_it, &it, sizeof it, cudaMemcpyHostToDevice);
  cudaMemcpy(d_eps, out.data(), sizeof(float) * out.size(), cudaMemcpyHostToDevice);
  if (perturbed) {
    cudaMalloc(&d_u, sizeof(float) * u.size());
    cudaMemcpy(d_u, u.data(), sizeof(float) * u.size(), cudaMemcpyHostToDevice);
  }
  mppi::DeviceBatch b;
  b.rollouts = K;
  b.stride = S;
  b.horizon = T;
  b.nu = nu;
  b.iter = d_it;
  if (!c->prepare(b, error)) {
    out.clear();
  } else {
    if (perturbed)
      c->enqueue_sample_perturbed(b, d_u, nominal_rollout, d_eps, nullptr);
    else
      c->enqueue_sample(b, d_eps, nullptr);
    const cudaError_t e = cudaDeviceSynchronize();
    if (e != cudaSuccess) {
      *error = cudaGetErrorString(e);
      out.clear();
    } else {
      cudaMemcpy(out.data(), d_eps, sizeof(float) * out.size(), cudaMemcpyDeviceToHost);
    }
  }
  cudaFree(d_it);
  cudaFree(d_eps);
  if (d_u) cudaFree(d_u);
  return out;
}
#endif

}  // namespace mppi_test

#ifdef MPPI_PLUGIN_HAS_CUDA
#define REQUIRE_SAMPLER_DEVICE()                                        \
  do {                                                                  \
    const std::string why_ = ::mppi_test::cuda_device_problem();        \
    if (!why_.empty()) GTEST_SKIP() << "no CUDA device: " << why_;      \
  } while (0)
#else
#define REQUIRE_SAMPLER_DEVICE() GTEST_SKIP() << "no CUDA device: this build has no CUDA backend"
#endif
