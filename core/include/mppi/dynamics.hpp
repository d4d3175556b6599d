// mppi/dynamics.hpp - the prediction model.
//
// A dynamics plugin declares the meaning of its state and control vectors,
// integrates a block of rollouts one step at a time (SoA, see types.hpp),
// projects sampled controls onto its feasible set, and converts between its
// vectors and the neutral message structures that transports use.
#pragma once

#include <string>
#include <vector>

#include "mppi/cuda.hpp"
#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

/// Which state elements hold the pose (-1: absent).
struct PoseLayout {
  int x = -1, y = -1, z = -1;  ///< position; z absent for planar models (z = 0)
  int yaw = -1;                ///< heading about z; absent only when declared so
};

/// The pose rule. Without an override (Dynamics::declare_pose_layout()), the
/// pose comes from the state spec's element names: x and y (required), z
/// (optional: planar without it), and the heading from the first element
/// named `yaw`, `psi` or `heading`, or `theta` in a planar spec (no z). A
/// spec the rule cannot read is an error at load time, naming the elements.
/// Returns false with a one-line reason.
bool resolve_pose_layout(const VectorSpec& state, PoseLayout* out, std::string* error);

class Dynamics : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kDynamics; }

  virtual const VectorSpec& state_spec() const = 0;
  virtual const VectorSpec& control_spec() const = 0;
  int nx() const { return state_spec().size(); }
  int nu() const { return control_spec().size(); }

  /// Hot path. For every lane: x_next = x + f(x, u) * dt (explicit Euler in
  /// the paper; a plugin may integrate differently). Views hold one step
  /// (steps == 1). Must not allocate, lock or log.
  virtual void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
                    const BatchView<float>& x_next) const = 0;

  /// Hot path. Project the applied controls of a block (any number of steps)
  /// onto the feasible set in place (a box by default; a model may clamp in
  /// its actuators' space). The cost and the update see the projected controls.
  virtual void project_controls(const BatchView<float>& u) const;

  /// Element-wise bounds used by the default projection (+-inf if none).
  virtual void control_bounds(float* lo, float* hi) const;

  /// Nominal input (the input that holds the model at rest); zeros by default.
  virtual void nominal_control(float* u) const;

  /// Wrap or normalise a state in place (e.g. angles); identity by default.
  virtual void normalize_state(float* x) const { (void)x; }

  /// Once per control cycle, before the optimizer runs: the state just
  /// received (normalised), its time [s], and the command sent in the previous
  /// cycle (null before the first and after a failsafe). A model may estimate
  /// an unmodelled disturbance from the stream (e.g. an optional
  /// external-force observer) and include it in step() and in its CUDA half
  /// until the next call. Control thread, not concurrent with step(); must
  /// not allocate, lock or log. Default: nothing.
  virtual void observe(const float* x, double time, const float* u_prev) {
    (void)x; (void)time; (void)u_prev;
  }
  /// Once per control cycle, before the optimizer runs (with the costs'
  /// Cost::set_reference()): the cycle's Reference. A model may take its
  /// speed_limit into its projection (project_controls(); on the GPU its
  /// enqueue_clamp() reads the same value from DeviceBatch::iter->reference).
  /// Control thread, not concurrent with step(); must not allocate, lock or
  /// log. Default: nothing.
  virtual void set_reference(const Reference& ref) { (void)ref; }
  /// Forget whatever observe() has estimated (the executive calls it when
  /// the state stream returns after a failsafe). Default: nothing.
  virtual void reset_observer() {}

  // ---- conversions for transports (not hot path) ----
  /// Odometry (ENU world pose, FLU body twist) -> state. False + reason if
  /// the model cannot use it.
  virtual bool state_from_odometry(const OdometryData& odom, float* x, std::string* error) const;
  /// State -> odometry (simulators, trajectories).
  virtual bool odometry_from_state(const float* x, OdometryData* odom, std::string* error) const;
  /// Control -> command message of the requested type.
  virtual bool command_to_actuators(const float* u, ActuatorsData* out, std::string* error) const;
  virtual bool command_to_wrench(const float* u, WrenchData* out, std::string* error) const;
  /// Explicit pose layout, for a state whose names the pose rule
  /// (resolve_pose_layout()) cannot read or a model without a heading: write
  /// *out and return true. Default: false (the rule applies).
  virtual bool declare_pose_layout(PoseLayout* out) const { (void)out; return false; }
  /// The layout in use: set by the core at load time (bind_pose_layout()),
  /// or on the first pose() call of a model used without a pipeline.
  const PoseLayout& pose_layout() const;
  /// Resolves and stores the layout (override or rule). False + reason.
  bool bind_pose_layout(std::string* error) const;
  /// Pose of a state (heading-only orientation). A model whose layout cannot
  /// be resolved (bind_pose_layout() fails) has its pose at the origin.
  Pose pose(const float* x) const;

  /// Failsafe modes this model offers besides the core's `nominal` (the
  /// nominal input) and `stop` (no command), e.g. "hold", "brake". Read once
  /// at load time; controller.failsafe must name one.
  virtual std::vector<std::string> failsafe_modes() const { return {}; }
  /// The command for failsafe mode `mode` (an index into failsafe_modes())
  /// at state `x` (the last valid estimate; may be null). Control thread,
  /// must not allocate. Default: nominal_control().
  virtual void failsafe_control(int mode, const float* x, float* u) const {
    (void)mode; (void)x; nominal_control(u);
  }

  /// The GPU implementation, or null.
  virtual DynamicsCuda* cuda() { return nullptr; }
  bool has_cuda() const override { return const_cast<Dynamics*>(this)->cuda() != nullptr; }

 private:
  mutable PoseLayout pose_layout_;
  mutable bool pose_bound_ = false;
};

}  // namespace mppi
