// simulator_loop.cpp - see mppi/dds/simulator_loop.hpp.
#include "mppi/dds/simulator_loop.hpp"
#include "mppi/dds/twist.hpp"
#include "mppi/interruptible_sleep.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace mppi {
namespace dds {

std::vector<Metric> SimulatorLoopResult::metrics() const {
  return {
      {"sim_steps", static_cast<double>(steps)},
      {"sim_commands_applied", static_cast<double>(applied)},
      {"sim_commands_rejected", static_cast<double>(rejected)},
      {"sim_command_inversion_residual_max", worst_residual},
      {"sim_lockstep_timeouts", static_cast<double>(timeouts)},
      {"sim_lockstep_repeats", static_cast<double>(repeats)},
  };
}

double invert_command(const Dynamics& dyn, bool wrench, const std::vector<double>& target, std::vector<float>* u) {
  const int nu = dyn.nu();
  const int m = static_cast<int>(target.size());
  auto forward = [&](const std::vector<float>& uu, Eigen::VectorXd* y) {
    std::string why;
    if (wrench) {
      WrenchData w;
      if (!dyn.command_to_wrench(uu.data(), &w, &why)) return false;
      *y = Eigen::VectorXd(6);
      (*y) << w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2];
    } else {
      ActuatorsData a;
      if (!dyn.command_to_actuators(uu.data(), &a, &why) || static_cast<int>(a.velocity.size()) != m) return false;
      *y = Eigen::Map<const Eigen::VectorXd>(a.velocity.data(), m);
    }
    return y->size() == m;
  };
  const Eigen::Map<const Eigen::VectorXd> tgt(target.data(), m);
  Eigen::VectorXd y;
  if (!forward(*u, &y)) return std::numeric_limits<double>::infinity();
  double err = (y - tgt).norm();
  const double scale = std::max(1.0, tgt.norm());
  double mu = 1e-6;
  for (int it = 0; it < 40 && err > 1e-7 * scale; ++it) {
    Eigen::MatrixXd J(m, nu);
    for (int j = 0; j < nu; ++j) {
      std::vector<float> up = *u;
      const float h = 1e-3f * std::max(1.0f, std::fabs(up[j]));
      up[j] += h;
      Eigen::VectorXd yp;
      if (!forward(up, &yp)) return std::numeric_limits<double>::infinity();
      J.col(j) = (yp - y) / static_cast<double>(h);
    }
    const Eigen::VectorXd g = J.transpose() * (y - tgt);
    Eigen::MatrixXd H = J.transpose() * J;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal().array() += mu * (1.0 + H.diagonal().array());
      const Eigen::VectorXd du = -A.ldlt().solve(g);
      std::vector<float> un = *u;
      for (int j = 0; j < nu; ++j) un[j] += static_cast<float>(du[j]);
      Eigen::VectorXd yn;
      if (forward(un, &yn) && (yn - tgt).norm() < err) {
        *u = un;
        y = yn;
        err = (yn - tgt).norm();
        mu = std::max(mu * 0.1, 1e-9);
        improved = true;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) break;  // at the best reachable point (e.g. saturated rotors)
  }
  return err / scale;
}

SimulatorLoopResult run_simulator_loop(Transport& sim, const Dynamics& dyn, ReferenceProvider* reference,
                                       SimulatorLockstep& link, const SimulatorLoopOptions& options, Logger& log,
                                       const std::atomic<bool>& stop) {
  SimulatorLoopResult r;
  const bool wrench = link.options().wrench;
  const bool twist = link.options().twist;
  TwistLayout twist_layout;
  const double period = 1.0 / options.rate;
  const int domain = link.node() ? link.node()->options().domain_id : 0;
  std::vector<float> u(dyn.nu(), 0.f);
  dyn.nominal_control(u.data());
  try {
    std::string layout_why;
    if (twist && !twist_layout.from_spec(dyn.control_spec(), &layout_why))
      throw std::runtime_error("cmd_vel commands: " + layout_why);
    sim.start();
    if (!options.quiet)
      log.info(fmt::format("{}: domain {} namespace '{}', {} at {} Hz; waiting for a controller", options.name,
                           domain, link.node() ? link.node()->options().node_namespace : std::string(),
                           options.free_run ? "free-run" : "lock-step", options.rate));
    link.await_controller(&stop);
    double t = sim.now();
    const double t0 = t;
    auto next_tick = std::chrono::steady_clock::now();
    OdometryData estimate, truth;
    std::vector<double> values;
    std::string why;
    while (!stop.load()) {
      const StateSample s = sim.latest_state();
      bool have_estimate = false, have_truth = false;
      if (s.x) {
        if (reference) {
          ReferenceInput in;
          in.time = t;
          in.state = s.x;
          in.pose = dyn.pose(s.x);
          reference->update(in);
        }
        have_estimate = dyn.odometry_from_state(s.x, &estimate, &why);
      }
      if (const float* xt = sim.true_state()) have_truth = dyn.odometry_from_state(xt, &truth, &why);
      if (options.on_step) options.on_step(t, have_estimate ? &estimate : nullptr);
      link.publish_step(t, have_estimate ? &estimate : nullptr, have_truth ? &truth : nullptr);

      // ---- the command for this step
      bool have = false;
      if (!options.free_run) {
        const SimulatorLockstep::Answer a = link.await_answer(t, &stop, &values);
        if (a == SimulatorLockstep::Answer::kTimeout) {
          ++r.timeouts;
          r.stop_reason = fmt::format("error: lock-step: no command for t={:.3f} s within {} s (is the controller "
                                      "running on domain {} with lockstep: true?)",
                                      t, link.options().timeout, domain);
          r.ok = false;
          break;
        }
        have = a == SimulatorLockstep::Answer::kCommand;
      } else {
        have = link.latest_command(&values) > r.applied;
      }
      if (have) {
        ++r.applied;
        double res = 0.0;
        if (twist && values.size() == 6) {
          twist_layout.to_controls({values[0], values[1], values[2], values[3], values[4], values[5]}, u.data());
          for (float v : u) if (!std::isfinite(v)) res = std::numeric_limits<double>::infinity();
        } else {
          res = invert_command(dyn, wrench, values, &u);
        }
        if (std::isfinite(res) && res < 1e-3) {
          r.worst_residual = std::max(r.worst_residual, res);
          CommandOut c;
          c.time = t;
          c.u = u.data();
          sim.send_command(c);
        } else {
          ++r.rejected;  // the previous command stays applied
          if (r.rejected <= 3)
            log.warn(fmt::format("{}: command at t={:.3f} s cannot be applied (residual {:.3g})", options.name, t,
                                 res));
        }
      }
      IterationReport rep;
      rep.iteration = r.steps;
      rep.time = t - t0;
      rep.reference = reference ? &reference->current() : nullptr;
      sim.report(rep);
      ++r.steps;
      std::string reason;
      if (sim.finished(&reason)) { r.stop_reason = reason; break; }
      if (options.duration > 0 && t - t0 >= options.duration - 1e-9) { r.stop_reason = "duration"; break; }
      t = t0 + static_cast<double>(r.steps) * period;
      sim.advance_to(t);
      if (options.free_run) {
        next_tick += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(period));
        sleep_until_or_stop(next_tick, stop);  // a signal ends the wait
      }
    }
    if (stop.load() && r.stop_reason.empty()) r.stop_reason = "signal";
  } catch (const std::exception& e) {
    r.ok = false;
    r.stop_reason = std::string("error: ") + e.what();
  }
  // Tell the controller the run is over (reliable; waits a little for the acknowledgement).
  link.finish(r.stop_reason);
  r.repeats = link.repeats();
  return r;
}

}  // namespace dds
}  // namespace mppi
