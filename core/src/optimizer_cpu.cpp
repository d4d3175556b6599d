// optimizer_cpu.cpp - the CPU backend of the MPPI update (paper, Algorithm 1).
//
// Work is split into blocks of kBlockLanes = 32 rollouts (K padded to a
// multiple of 32; padded lanes are simulated but get weight 0). Each block is
// one task for the thread pool: sample, add the nominal sequence, project,
// roll out, evaluate costs and control terms, sum S_k backwards in double.
// Every block writes only its own slots, so the schedule does not matter.
// Weights are then computed on the calling thread in rollout order, and the
// update u_t += sum_k w_k du_tk is split over time steps (each (t, j) summed
// by one task over blocks in order, lanes in fixed order at the end): the
// result is bit-identical for any thread count.
//
// Control terms (per step, for the applied v = clamp(u + eps), du = v - u):
//     1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du,   R = lambda Sigma^-1
// with Sigma the sampler's configured covariance in both noise conventions
// (Williams: eps ~ N(0, nu Sigma), the formula unchanged as written there).
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "mppi/optimizer.hpp"
#include "nominal_sequence.hpp"
#include "mppi/crash_report.hpp"
#include "optimizer_internal.hpp"
#include "thread_pool.hpp"

namespace mppi {

namespace {

constexpr int L = kBlockLanes;
constexpr int kUpdateSteps = 8;  // time steps per update task

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct alignas(64) Scratch {
  std::vector<float> x;       // (T+1) * nx * L states of the block
  std::vector<float> qbuf;    // T * L running cost of one plugin
  std::vector<double> step;   // T * L weighted step costs (double)
  float term[L];
  double term_d[L];
  double t_sample = 0, t_rollout = 0, t_cost = 0;
};

class CpuOptimizer final : public Optimizer {
 public:
  CpuOptimizer(const ControllerSettings& s, const PipelinePlugins& p, const ProblemSetup& ps)
      : p_(p), ps_(ps), pool_(s.threads), seq_(ps.T, ps.nu, ps.tail, ps.nominal_u, ps.history_length) {
    const int T = ps_.T, nu = ps_.nu, nx = ps_.nx;
    const std::size_t blk_v = static_cast<std::size_t>(T) * nu * L;
    u_ = seq_.controls();
    v_.assign(blk_v * ps_.blocks, 0.f);
    S_.assign(ps_.Kp, 0.0);
    w_.assign(ps_.Kp, 0.0);
    if (ps_.cost_to_go) {
      ctg_.assign(static_cast<std::size_t>(T) * ps_.Kp, 0.0);
      wt_.assign(static_cast<std::size_t>(T) * ps_.Kp, 0.0);
      t_ok_.assign(T, 0);
    }
    block_active_.assign(ps_.blocks, 0);
    weights_out_.assign(ps_.K, 0.0);
    costs_out_.assign(ps_.K, 0.0);
    scratch_.resize(pool_.size());
    for (auto& sc : scratch_) {
      sc.x.assign(static_cast<std::size_t>(T + 1) * nx * L, 0.f);
      sc.qbuf.assign(static_cast<std::size_t>(T) * L, 0.f);
      sc.step.assign(static_cast<std::size_t>(T) * L, 0.0);
    }
    acc_.assign(static_cast<std::size_t>(T) * nu * L, 0.0);
    Ru_.assign(static_cast<std::size_t>(T) * nu, 0.f);
    c0_.assign(T, 0.0);
    R_.assign(ps_.R.begin(), ps_.R.end());
    Rf_.resize(R_.size());
    for (std::size_t i = 0; i < R_.size(); ++i) Rf_[i] = static_cast<float>(R_[i]);
    for (int j = 0; j < nu; ++j) Rdiag_[j] = Rf_[static_cast<std::size_t>(j) * nu + j];
    nom_v_.assign(blk_v, 0.f);
    nom_x_.assign(static_cast<std::size_t>(T + 1) * nx * L, 0.f);
    nom_states_.assign(static_cast<std::size_t>(T + 1) * nx, 0.f);
    std::fill(std::begin(x0_), std::end(x0_), 0.f);
    ctrl_a_ = 1.0f - 1.0f / static_cast<float>(ps_.nu_factor);
    // Recorded rollouts (visualize_rollouts): ascending indices, so the ones of
    // block b are vis_begin_[b] .. vis_begin_[b + 1] - 1.
    vis_x_.assign(ps_.vis_index.size() * static_cast<std::size_t>(T + 1) * nx, 0.f);
    vis_begin_.assign(ps_.blocks + 1, 0);
    for (int b = 0, r = 0; b <= ps_.blocks; ++b) {
      while (r < static_cast<int>(ps_.vis_index.size()) && ps_.vis_index[r] < b * L) ++r;
      vis_begin_[b] = r;
    }
    if (p_.parameterization && !p_.parameterization->identity()) {
      par_ = p_.parameterization.get();
      P_ = ps_.param_steps;
      theta_.assign(static_cast<std::size_t>(P_) * nu, 0.f);
      th_.assign(static_cast<std::size_t>(P_) * nu * L * ps_.blocks, 0.f);
    }
    std::fill(std::begin(anchor_), std::end(anchor_), 0.f);
    p_.sampler->set_scale(ps_.williams ? ps_.nu_factor : 1.0);
    reset(nullptr);
  }

  Backend backend() const override { return Backend::kCpu; }
  int rollouts() const override { return ps_.K; }
  int horizon() const override { return ps_.T; }
  int nx() const override { return ps_.nx; }
  int nu() const override { return ps_.nu; }

  void reset(const float* u_init) override {
    seq_.reset(u_init);
    if (par_) {
      // theta relative to the sequence's u_0, then u as theta gives it.
      std::memcpy(anchor_, u_, sizeof(float) * ps_.nu);
      par_->from_controls(u_, anchor_, theta_.data());
      map_nominal();
    }
  }

  void set_reference(const Reference& ref) override {
    {
      crash::CallScope in(p_.dynamics->instance_name(), "Dynamics::set_reference");
      p_.dynamics->set_reference(ref);
    }
    for (auto& c : p_.costs) {
      crash::CallScope in(c.cost->instance_name(), "Cost::set_reference");
      c.cost->set_reference(ref);
    }
  }

  const float* iterate(const float* x0) override {
    const auto t_start = Clock::now();
    const int nx = ps_.nx, nu = ps_.nu, T = ps_.T;
    std::memcpy(x0_, x0, sizeof(float) * nx);
    for (auto& sc : scratch_) sc.t_sample = sc.t_rollout = sc.t_cost = 0;
    double t_update = 0, t_smooth = 0;
    bool any_update = false;
    if (par_) map_nominal();
    const float* base = par_ ? theta_.data() : u_;
    const int steps = par_ ? P_ : T;
    for (int it = 0; it < ps_.iterations; ++it) {
      // Per-step constants of the control terms: Ru_t and 1/2 u_t'R u_t
      // (theta's with a parameterisation).
      for (int t = 0; t < steps; ++t) {
        const float* ut = &base[static_cast<std::size_t>(t) * nu];
        double c0 = 0.0;
        for (int i = 0; i < nu; ++i) {
          double r = 0.0;
          for (int j = 0; j < nu; ++j) r += R_[static_cast<std::size_t>(i) * nu + j] * ut[j];
          Ru_[static_cast<std::size_t>(t) * nu + i] = static_cast<float>(r);
          c0 += 0.5 * ut[i] * r;
        }
        c0_[t] = c0;
      }
      noise_iteration_ = diag_.iteration;
      record_ = it == ps_.iterations - 1 && !vis_x_.empty();
      pool_.run(&CpuOptimizer::block_task, this, ps_.blocks);
      const auto t_u0 = Clock::now();
      any_update |= weights_and_update();
      if (par_) map_nominal();
      diag_.iteration += 1;
      t_update += ms_since(t_u0, Clock::now());
    }
    const auto t_s0 = Clock::now();
    if (any_update) {
      if (p_.smoother) {
        crash::CallScope in(p_.smoother->instance_name(), "Smoother::smooth");
        p_.smoother->smooth(u_, T, nu, seq_.history(), seq_.history_length());
      }
      BatchView<float> seq{u_, T, nu, 1, 1};
      crash::CallScope in(p_.dynamics->instance_name(), "Dynamics::project_controls");
      p_.dynamics->project_controls(seq);
    }
    seq_.publish();
    const auto t_end = Clock::now();
    t_smooth = ms_since(t_s0, t_end);
    double s = 0, r = 0, c = 0;
    for (const auto& sc : scratch_) { s += sc.t_sample; r += sc.t_rollout; c += sc.t_cost; }
    const double n = static_cast<double>(scratch_.size());
    times_.sample = s / n;
    times_.rollout = r / n;
    times_.cost = c / n;
    times_.update = t_update;
    times_.smooth = t_smooth;
    times_.total = ms_since(t_start, t_end);
    return seq_.command();
  }

  void shift() override {
    if (!par_) {
      seq_.shift();
      return;
    }
    // theta moves by one step; the executed command becomes the anchor.
    const int nu = ps_.nu;
    float tail[kMaxControlDim];
    std::memcpy(tail, &u_[static_cast<std::size_t>(ps_.T - 1) * nu], sizeof(float) * nu);
    seq_.init_tail(tail);
    seq_.shift();
    std::memcpy(anchor_, seq_.command(), sizeof(float) * nu);
    par_->shift(theta_.data(), tail);
    map_nominal();
  }

  const float* nominal_controls() const override { return u_; }

  const float* nominal_states() override {
    const int T = ps_.T, nu = ps_.nu, nx = ps_.nx;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j) {
        float* p = &nom_v_[(static_cast<std::size_t>(t) * nu + j) * L];
        for (int l = 0; l < L; ++l) p[l] = u_[static_cast<std::size_t>(t) * nu + j];
      }
    rollout(nom_v_.data(), nom_x_.data());
    for (int t = 0; t <= T; ++t)
      for (int i = 0; i < nx; ++i)
        nom_states_[static_cast<std::size_t>(t) * nx + i] = nom_x_[(static_cast<std::size_t>(t) * nx + i) * L];
    return nom_states_.data();
  }

  const std::vector<double>& weights() override {
    std::memcpy(weights_out_.data(), w_.data(), sizeof(double) * ps_.K);
    return weights_out_;
  }
  const std::vector<double>& costs() override {
    std::memcpy(costs_out_.data(), S_.data(), sizeof(double) * ps_.K);
    return costs_out_;
  }
  const OptimizerDiagnostics& diagnostics() const override { return diag_; }
  const StageTimes& last_times() const override { return times_; }

  const float* rollout_states(int* count) override {
    const int n = static_cast<int>(ps_.vis_index.size());
    if (count) *count = n;
    return n > 0 ? vis_x_.data() : nullptr;
  }

 private:
  static void block_task(void* self, int b, int worker) {
    static_cast<CpuOptimizer*>(self)->process_block(b, worker);
  }
  static void update_task(void* self, int chunk, int worker) {
    (void)worker;
    static_cast<CpuOptimizer*>(self)->update_chunk(chunk);
  }

  float* block_v(int b) { return v_.data() + static_cast<std::size_t>(b) * ps_.T * ps_.nu * L; }
  float* block_theta(int b) { return th_.data() + static_cast<std::size_t>(b) * P_ * ps_.nu * L; }

  // u = to_controls(theta) for the nominal sequence (one lane).
  void map_nominal() {
    BatchView<const float> th{theta_.data(), P_, ps_.nu, 1, 1};
    BatchView<float> uv{u_, ps_.T, ps_.nu, 1, 1};
    crash::CallScope in(par_->instance_name(), "Parameterization::to_controls");
    par_->to_controls(th, anchor_, uv);
  }

  // x (T+1) x nx x L from x0_ under applied controls v (T x nu x L).
  void rollout(const float* v, float* x) const {
    const int nx = ps_.nx, nu = ps_.nu, T = ps_.T;
    for (int i = 0; i < nx; ++i)
      for (int l = 0; l < L; ++l) x[i * L + l] = x0_[i];
    crash::CallScope in(p_.dynamics->instance_name(), "Dynamics::step");
    for (int t = 0; t < T; ++t) {
      BatchView<const float> xv{x + static_cast<std::size_t>(t) * nx * L, 1, nx, L, L};
      BatchView<const float> uv{v + static_cast<std::size_t>(t) * nu * L, 1, nu, L, L};
      BatchView<float> xn{x + static_cast<std::size_t>(t + 1) * nx * L, 1, nx, L, L};
      p_.dynamics->step(xv, uv, ps_.dt, xn);
    }
  }

  void process_block(int b, int worker) {
    Scratch& sc = scratch_[worker];
    const int nx = ps_.nx, nu = ps_.nu, T = ps_.T;
    float* V = block_v(b);
    const auto t0 = Clock::now();
    // 1. noise, 2. v = u + eps (rollout 0 unperturbed), 3. projection.
    BatchView<float> vv{V, T, nu, L, L};
    if (par_) {
      perturb_theta(b, vv);
    } else {
      {
        crash::CallScope in(p_.sampler->instance_name(), "Sampler::sample");
        NoiseKey key{ps_.seed, noise_iteration_, b * L};
        key.nominal = u_;  // the controls the noise is added to (mixture's absolute components)
        p_.sampler->sample(key, vv);
      }
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < nu; ++j) {
          const float uj = u_[static_cast<std::size_t>(t) * nu + j];
          float* p = V + (static_cast<std::size_t>(t) * nu + j) * L;
          for (int l = 0; l < L; ++l) p[l] += uj;
        }
      if (b == 0 && ps_.nominal_rollout)
        for (int t = 0; t < T; ++t)
          for (int j = 0; j < nu; ++j)
            V[(static_cast<std::size_t>(t) * nu + j) * L] = u_[static_cast<std::size_t>(t) * nu + j];
    }
    {
      crash::CallScope in(p_.dynamics->instance_name(), "Dynamics::project_controls");
      p_.dynamics->project_controls(vv);
    }
    const auto t1 = Clock::now();
    // 4. roll out.
    float* x = sc.x.data();
    rollout(V, x);
    if (record_) record_rollouts(b, x);
    const auto t2 = Clock::now();
    // 5. state costs (weighted, double) and control terms.
    double* step = sc.step.data();
    if (par_) {
      // theta's control terms at steps 0..P-1 (their sum is what counts), then the
      // parameterisation's own cost of the projected controls.
      control_terms(theta_.data(), block_theta(b), P_, step);
      for (std::size_t i = static_cast<std::size_t>(P_) * L; i < static_cast<std::size_t>(T) * L; ++i) step[i] = 0.0;
      crash::CallScope in(par_->instance_name(), "Parameterization::control_cost");
      par_->control_cost(BatchView<const float>{V, T, nu, L, L}, anchor_, step);
    } else {
      control_terms(u_, V, T, step);  // initialises step(t, l) with the control terms
    }
    for (int l = 0; l < L; ++l) sc.term_d[l] = 0.0;
    BatchView<const float> xs{x + static_cast<std::size_t>(nx) * L, T, nx, L, L};
    BatchView<const float> us{V, T, nu, L, L};
    BatchView<const float> xT{x + static_cast<std::size_t>(T) * nx * L, 1, nx, L, L};
    for (const auto& wc : p_.costs) {
      {
        crash::CallScope in(wc.cost->instance_name(), "Cost::running_cost");
        wc.cost->running_cost(xs, us, sc.qbuf.data(), L);
      }
      const double w = wc.weight;
      const float* q = sc.qbuf.data();
      for (int i = 0; i < T * L; ++i) step[i] += w * static_cast<double>(q[i]);
      crash::CallScope in(wc.cost->instance_name(), "Cost::terminal_cost");
      wc.cost->terminal_cost(xT, sc.term);
      for (int l = 0; l < L; ++l) sc.term_d[l] += w * static_cast<double>(sc.term[l]);
    }
    // 6. S_k (and the cost-to-go) summed backwards from the terminal cost.
    double acc[L];
    for (int l = 0; l < L; ++l) acc[l] = sc.term_d[l];
    const int k0 = b * L;
    for (int t = T - 1; t >= 0; --t) {
      const double* st = step + static_cast<std::size_t>(t) * L;
      for (int l = 0; l < L; ++l) acc[l] += st[l];
      if (ps_.cost_to_go) {
        double* c = &ctg_[static_cast<std::size_t>(t) * ps_.Kp + k0];
        for (int l = 0; l < L; ++l) c[l] = acc[l];
      }
    }
    for (int l = 0; l < L; ++l) S_[k0 + l] = acc[l];
    const auto t3 = Clock::now();
    sc.t_sample += ms_since(t0, t1);
    sc.t_rollout += ms_since(t1, t2);
    sc.t_cost += ms_since(t2, t3);
  }

  // theta_k = theta + eps (rollout 0 unperturbed with nominal_rollout), then
  // the block's controls V = to_controls(theta_k).
  void perturb_theta(int b, const BatchView<float>& vv) {
    const int nu = ps_.nu, P = P_;
    float* TH = block_theta(b);
    BatchView<float> tv{TH, P, nu, L, L};
    {
      crash::CallScope in(p_.sampler->instance_name(), "Sampler::sample");
      p_.sampler->sample(NoiseKey{ps_.seed, noise_iteration_, b * L}, tv);
    }
    for (int t = 0; t < P; ++t)
      for (int j = 0; j < nu; ++j) {
        const float tj = theta_[static_cast<std::size_t>(t) * nu + j];
        float* p = TH + (static_cast<std::size_t>(t) * nu + j) * L;
        for (int l = 0; l < L; ++l) p[l] += tj;
      }
    if (b == 0 && ps_.nominal_rollout)
      for (int t = 0; t < P; ++t)
        for (int j = 0; j < nu; ++j)
          TH[(static_cast<std::size_t>(t) * nu + j) * L] = theta_[static_cast<std::size_t>(t) * nu + j];
    crash::CallScope in(par_->instance_name(), "Parameterization::to_controls");
    par_->to_controls(BatchView<const float>{TH, P, nu, L, L}, anchor_, vv);
  }

  // Copies the recorded lanes of block b from its SoA states x ((T+1) x nx x L)
  // into vis_x_ (per rollout (T+1) x nx). Each block writes only its own rollouts.
  void record_rollouts(int b, const float* x) {
    const int nx = ps_.nx, steps = ps_.T + 1;
    for (int r = vis_begin_[b]; r < vis_begin_[b + 1]; ++r) {
      const int l = ps_.vis_index[r] - b * L;
      float* dst = &vis_x_[static_cast<std::size_t>(r) * steps * nx];
      for (int t = 0; t < steps; ++t)
        for (int i = 0; i < nx; ++i)
          dst[static_cast<std::size_t>(t) * nx + i] = x[(static_cast<std::size_t>(t) * nx + i) * L + l];
    }
  }

  // step(t, l) = 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du for du = v - u
  // (written, not added: this initialises the step costs of the block).
  // `base`: the nominal sequence the terms are taken about (u, or theta with
  // `steps` = P steps); V holds its perturbed copy.
  void control_terms(const float* base, const float* V, int steps, double* step) const {
    const int nu = ps_.nu, T = steps;
    const float a = 0.5f * ctrl_a_;
    for (int t = 0; t < T; ++t) {
      const float* ut = &base[static_cast<std::size_t>(t) * nu];
      const float* Ru = &Ru_[static_cast<std::size_t>(t) * nu];
      float lin[L], quad[L];
      for (int l = 0; l < L; ++l) { lin[l] = 0.f; quad[l] = 0.f; }
      if (ps_.r_diagonal) {
        for (int j = 0; j < nu; ++j) {
          const float* vp = V + (static_cast<std::size_t>(t) * nu + j) * L;
          const float uj = ut[j], ruj = Ru[j], rjj = Rdiag_[j];
          for (int l = 0; l < L; ++l) {
            const float du = vp[l] - uj;
            lin[l] += ruj * du;
            quad[l] += rjj * du * du;
          }
        }
      } else {
        for (int i = 0; i < nu; ++i) {
          const float* vi = V + (static_cast<std::size_t>(t) * nu + i) * L;
          const float ui = ut[i], rui = Ru[i];
          float rdu[L];
          for (int l = 0; l < L; ++l) rdu[l] = 0.f;
          for (int j = 0; j < nu; ++j) {
            const float* vj = V + (static_cast<std::size_t>(t) * nu + j) * L;
            const float uj = ut[j], rij = Rf_[static_cast<std::size_t>(i) * nu + j];
            for (int l = 0; l < L; ++l) rdu[l] += rij * (vj[l] - uj);
          }
          for (int l = 0; l < L; ++l) {
            const float dui = vi[l] - ui;
            lin[l] += rui * dui;
            quad[l] += dui * rdu[l];
          }
        }
      }
      double* st = step + static_cast<std::size_t>(t) * L;
      const double c0 = c0_[t];
      for (int l = 0; l < L; ++l) st[l] = c0 + static_cast<double>(a * quad[l] + lin[l]);
    }
  }

  // Weights (calling thread, rollout order) and the parallel update. Returns
  // false when every rollout was rejected (sequence held).
  bool weights_and_update() {
    const int K = ps_.K, T = ps_.T;
    double s_min = 0, mean = 0, ess = 0;
    // (w_ is the bisection's scratch: compute_weights() writes it next.)
    const double lambda = ps_.adaptive ? adaptive_temperature(S_.data(), K, ps_.ess_goal, ps_.log_lambda_lo,
                                                              ps_.log_lambda_hi, ps_.temperature_steps, w_.data())
                                       : ps_.lambda;
    const int finite = compute_weights(S_.data(), K, lambda, w_.data(), &s_min, &mean, &ess);
    for (int k = K; k < ps_.Kp; ++k) w_[k] = 0.0;
    diag_.rejected = K - finite;
    diag_.rejected_total += static_cast<std::uint64_t>(K - finite);
    diag_.all_rejected = finite == 0;
    diag_.min_cost = s_min;
    diag_.mean_cost = mean;
    diag_.effective_sample_size = ess;
    diag_.lambda = lambda;
    if (finite == 0) return false;
    if (ps_.cost_to_go) {
      for (int t = 0; t < T; ++t) {
        double* wt = &wt_[static_cast<std::size_t>(t) * ps_.Kp];
        double a, b, c;
        t_ok_[t] = compute_weights(&ctg_[static_cast<std::size_t>(t) * ps_.Kp], K, lambda, wt, &a, &b, &c) > 0;
        for (int k = K; k < ps_.Kp; ++k) wt[k] = 0.0;
      }
      for (int b = 0; b < ps_.blocks; ++b) block_active_[b] = 1;
    } else {
      for (int b = 0; b < ps_.blocks; ++b) {
        char any = 0;
        for (int l = 0; l < L; ++l) any |= w_[b * L + l] != 0.0;
        block_active_[b] = any;
      }
    }
    const int steps = par_ ? P_ : T;
    pool_.run(&CpuOptimizer::update_task, this, (steps + kUpdateSteps - 1) / kUpdateSteps);
    return true;
  }

  // u_t += sum_k w_k (v_tk - u_t), or theta's with a parameterisation.
  void update_chunk(int chunk) {
    const int nu = ps_.nu, T = par_ ? P_ : ps_.T;
    float* const base = par_ ? theta_.data() : u_;
    const int t0 = chunk * kUpdateSteps, t1 = std::min(T, t0 + kUpdateSteps);
    double* acc = &acc_[static_cast<std::size_t>(t0) * nu * L];
    const std::size_t n = static_cast<std::size_t>(t1 - t0) * nu * L;
    for (std::size_t i = 0; i < n; ++i) acc[i] = 0.0;
    for (int b = 0; b < ps_.blocks; ++b) {
      if (!block_active_[b]) continue;
      const float* V = par_ ? block_theta(b) : block_v(b);
      for (int t = t0; t < t1; ++t) {
        if (ps_.cost_to_go && !t_ok_[t]) continue;
        const double* w = ps_.cost_to_go ? &wt_[static_cast<std::size_t>(t) * ps_.Kp + b * L] : &w_[b * L];
        for (int j = 0; j < nu; ++j) {
          const float uj = base[static_cast<std::size_t>(t) * nu + j];
          const float* vp = V + (static_cast<std::size_t>(t) * nu + j) * L;
          double* ap = &acc_[(static_cast<std::size_t>(t) * nu + j) * L];
          for (int l = 0; l < L; ++l) ap[l] += w[l] * static_cast<double>(vp[l] - uj);
        }
      }
    }
    for (int t = t0; t < t1; ++t)
      for (int j = 0; j < nu; ++j) {
        const double* ap = &acc_[(static_cast<std::size_t>(t) * nu + j) * L];
        double d = 0.0;
        for (int l = 0; l < L; ++l) d += ap[l];
        float& u = base[static_cast<std::size_t>(t) * nu + j];
        u = static_cast<float>(static_cast<double>(u) + d);
      }
  }

  PipelinePlugins p_;
  ProblemSetup ps_;
  ThreadPool pool_;
  NominalSequence seq_;  // u, the command, the executed-control history
  float* u_ = nullptr;   // seq_.controls()
  std::uint64_t noise_iteration_ = 0;
  std::vector<float> v_;
  std::vector<double> S_, w_, ctg_, wt_;
  std::vector<char> t_ok_, block_active_;
  std::vector<double> weights_out_, costs_out_;
  std::vector<Scratch> scratch_;
  std::vector<double> acc_;
  std::vector<float> Ru_;
  std::vector<double> c0_;
  std::vector<double> R_;
  std::vector<float> Rf_;
  float Rdiag_[kMaxControlDim] = {};
  float ctrl_a_ = 0.f;
  std::vector<float> nom_v_, nom_x_, nom_states_;
  std::vector<float> vis_x_;    // recorded rollouts, N x (T+1) x nx
  std::vector<int> vis_begin_;  // first recorded rollout of each block (blocks + 1)
  bool record_ = false;         // this update records (the last of iterate())
  float x0_[kMaxStateDim];
  Parameterization* par_ = nullptr;  // null: u is sampled itself (no or `direct` parameterisation)
  int P_ = 0;                        // theta steps
  std::vector<float> theta_;         // nominal theta, P x nu
  std::vector<float> th_;            // perturbed theta per block, P x nu x L each
  float anchor_[kMaxControlDim];     // the last command sent (to_controls' anchor)
  OptimizerDiagnostics diag_;
  StageTimes times_;
};

}  // namespace

std::unique_ptr<Optimizer> create_cpu_optimizer(const ControllerSettings& settings,
                                                const PipelinePlugins& plugins,
                                                const ProblemSetup& setup, std::string* error,
                                                Logger* logger) {
  (void)logger;
  try {
    return std::make_unique<CpuOptimizer>(settings, plugins, setup);
  } catch (const std::exception& e) {
    if (error) *error = fmt::format("optimizer: cannot allocate the CPU buffers: {}", e.what());
    return nullptr;
  }
}

}  // namespace mppi
