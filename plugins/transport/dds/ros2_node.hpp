// ros2_node.hpp - what makes the `dds` transport a ROS 2 node beyond its
// topics: the parameter services over the executive's parameters, the
// lifecycle (managed node) with the bond heartbeat, Nav2's follow_path
// action, all served by one ServiceHost thread (mppi/dds/service.hpp,
// ros2_parameters.hpp, ros2_lifecycle.hpp, ros2_follow_path.hpp; docs/ros2.md).
//
// The transport calls: declare() from on_declare_parameters, init() once its
// node exists, attach_controls() when the executive hands them over,
// start()/stop(), and, on the control thread, command() (atomic loads: is
// the node commanding?), poll_path() and finished(); on its I/O thread
// on_pose() with the robot's position.
//
// Under a managed node (mppi/dds/ros2_lifecycle.hpp, ManagedNode: mppi_run
// builds the pipeline on configure) the lifecycle services are the
// program's; this node follows that lifecycle's state and serves the
// parameter services and follow_path.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "mppi/dds/latest_slot.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/ros2_follow_path.hpp"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/ros2_parameters.hpp"
#include "mppi/dds/service.hpp"
#include "mppi/executive_controls.hpp"
#include "mppi/parameters.hpp"
#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {
namespace dds {

class Ros2Node {
 public:
  enum class Inactive { kQuiet, kNominal };

  void declare(ParameterDeclarer& p);
  /// Makes the service host and the lifecycle services (when configured).
  /// frame_id: the controller's frame (follow_path brings paths into it
  /// through tf, the transport's TF buffer; null without TF). Throws PluginError.
  void init(Node* node, Logger* logger, const std::string& instance, const std::vector<float>& nominal_u,
            const std::string& frame_id, const tf::TfBuffer* tf);
  /// Serves the parameter services over `controls` (when configured).
  void attach_controls(ExecutiveControls* controls);
  void start();
  void stop();

  /// Control thread: the command to publish, or null when the node does not
  /// command now (lifecycle not active and inactive_command quiet).
  const float* command(const float* u) const {
    const bool active = !lifecycle_ || lc_view_->state() == kStateActive;
    if (active && (!fp_ || fp_->executing())) return u;
    return inactive_ == Inactive::kNominal ? nominal_.data() : nullptr;
  }
  /// Control thread: a new follow_path goal's path (*path keeps its capacity).
  bool poll_path(std::vector<Pose>* path) {
    if (!fp_ || !path_slot_.update()) return false;
    *path = path_slot_.front();
    return true;
  }
  /// I/O thread: the robot's position at time t (steady seconds).
  void on_pose(double t, const std::array<double, 3>& p) {
    if (fp_) fp_->update_pose(t, p);
  }
  /// True once the lifecycle reached finalized (shutdown), or, under a
  /// managed node (ManagedNode), when it ends the run.
  bool finished(std::string* reason) const;
  void append_metrics(std::vector<Metric>* m) const;

 private:
  bool params_ = true, lifecycle_ = false;
  double bond_period_ = 0.1, bond_timeout_ = 4.0, service_timeout_ = 2.0;
  int queue_ = 64;
  bool follow_path_ = false;
  FollowPathServer::Options fp_options_;
  Inactive inactive_ = Inactive::kQuiet;
  std::vector<float> nominal_;
  Logger* logger_ = nullptr;
  std::string instance_;
  Node* node_ = nullptr;
  std::unique_ptr<ServiceHost> host_;
  std::unique_ptr<Lifecycle> lc_;  // a lifecycle of its own (no managed node)
  ManagedNode* managed_ = nullptr;  // the program's lifecycle (mppi_run), which outlives this node
  Lifecycle* lc_view_ = nullptr;    // lc_ or the managed node's
  std::unique_ptr<ParameterServices> parameters_;
  std::unique_ptr<FollowPathServer> fp_;
  LatestSlot<std::vector<Pose>> path_slot_;
};

}  // namespace dds
}  // namespace mppi
