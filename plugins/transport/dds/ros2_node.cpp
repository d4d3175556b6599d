// ros2_node.cpp - see ros2_node.hpp.
#include "ros2_node.hpp"

namespace mppi {
namespace dds {

void Ros2Node::declare(ParameterDeclarer& p) {
  p.add("parameter_services", &params_, true)
      .describe("serve the ROS 2 parameter services (ros2 param) over every plugin parameter and the controller "
                "settings, and publish /parameter_events");
  p.add("lifecycle", &lifecycle_, false)
      .describe("a ROS 2 managed node: starts unconfigured, serves the lifecycle services and commands only while "
                "active; false: commands from the start");
  p.add_enum("inactive_command", &inactive_, Inactive::kQuiet,
             {{"quiet", Inactive::kQuiet}, {"nominal", Inactive::kNominal}})
      .describe("with lifecycle, while not active: publish nothing (quiet) or the dynamics' nominal control");
  p.add("bond_heartbeat_period", &bond_period_, 0.1).range(0, 10).unit("s")
      .describe("with lifecycle: bond/Status heartbeat period from activation on (Nav2's lifecycle manager); 0 = "
                "no bond (set the manager's bond_timeout to 0)");
  p.add("bond_heartbeat_timeout", &bond_timeout_, 4.0).positive().unit("s")
      .describe("heartbeat timeout announced in bond/Status");
  p.add("service_queue", &queue_, 64).range(1, 100000)
      .describe("requests per service waiting for the handler; more are dropped and counted");
  p.add("service_timeout", &service_timeout_, 2.0).positive().unit("s")
      .describe("how long a parameter request waits for the control loop to take it");
  p.add("follow_path", &follow_path_, false)
      .describe("serve Nav2's follow_path action (nav2_msgs/action/FollowPath): its path is the reference, and the "
                "node commands only while a goal executes");
  p.add("follow_path_name", &fp_options_.name, std::string("follow_path")).describe("the action's name");
  p.add("goal_tolerance", &fp_options_.goal_tolerance, 0.25).positive().unit("m")
      .describe("follow_path succeeds within this xy distance of the path's last pose (Nav2 xy_goal_tolerance)");
  p.add("progress_radius", &fp_options_.progress_radius, 0.5).positive().unit("m")
      .describe("follow_path aborts (FAILED_TO_MAKE_PROGRESS) when the robot moves less than this in progress_time");
  p.add("progress_time", &fp_options_.progress_time, 10.0).positive().unit("s")
      .describe("Nav2 movement_time_allowance");
  p.add("follow_path_timeout", &fp_options_.timeout, 0.0).at_least(0).unit("s")
      .describe("follow_path aborts (CONTROLLER_TIMED_OUT) after this long; 0 = no limit");
}

void Ros2Node::init(Node* node, Logger* logger, const std::string& instance, const std::vector<float>& nominal_u,
                    const std::string& frame_id, const tf::TfBuffer* tf) {
  node_ = node;
  logger_ = logger;
  instance_ = instance;
  nominal_ = nominal_u;
  if (!params_ && !lifecycle_ && !follow_path_) return;
  host_ = std::make_unique<ServiceHost>(node);
  if (lifecycle_) managed_ = find_managed_node(managed_node_key(node->options().domain_id,
                                                                 node->options().node_namespace,
                                                                 node->options().node_name));
  if (managed_) {
    lc_view_ = managed_->lifecycle;
    if (logger_) logger_->info(instance_ + ": lifecycle run by the program (configure built this pipeline)");
  } else if (lifecycle_) {
    Lifecycle::Hooks hooks;
    auto note = [this](const char* what) {
      return [this, what](std::string*) {
        if (logger_) logger_->info(instance_ + ": lifecycle " + what);
        return true;
      };
    };
    hooks.configure = note("configured (the pipeline was built at start; not commanding)");
    hooks.activate = note("active: commanding");
    hooks.deactivate = [this](std::string*) {
      if (fp_) fp_->abort_all(kFollowPathUnknown, "the controller was deactivated");
      if (logger_) logger_->info(instance_ + ": lifecycle inactive: not commanding");
      return true;
    };
    hooks.cleanup = note("cleaned up: unconfigured");
    hooks.shutdown = note("shut down: the run ends");
    Lifecycle::BondOptions bo;
    bo.heartbeat_period = bond_period_;
    bo.heartbeat_timeout = bond_timeout_;
    lc_ = std::make_unique<Lifecycle>(hooks, bo);
    lc_view_ = lc_.get();
    std::string err;
    if (!lc_->attach(host_.get(), &err)) throw PluginError("lifecycle services: " + err);
  }
  if (follow_path_) {
    fp_options_.frame_id = frame_id;
    fp_options_.tf = tf;
    fp_ = std::make_unique<FollowPathServer>(
        fp_options_, [this] { return !lifecycle_ || lc_view_->state() == kStateActive; },
        [this](const std::vector<Pose>& path) {  // handler thread: the only producer
          path_slot_.back() = path;
          path_slot_.publish();
        });
    std::string err;
    if (!fp_->attach(host_.get(), &err)) throw PluginError("follow_path action: " + err);
    if (managed_)  // the program's lifecycle left active: the executing goal ends (this host's thread)
      host_->add_periodic(0.02, [this] {
        if (fp_->executing() && lc_view_->state() != kStateActive)
          fp_->abort_all(kFollowPathUnknown, "the controller was deactivated");
      });
  }
}

void Ros2Node::attach_controls(ExecutiveControls* controls) {
  if (!controls) {  // the executive goes: no handler may reach it any more
    if (host_ && parameters_) host_->stop();
    return;
  }
  if (!params_ || !host_ || parameters_) return;
  const NodeOptions& o = node_->options();
  std::string full = ros_name(o.node_namespace, o.node_name, "~/x");  // "/ns/node/x"
  full.resize(full.size() - 2);
  parameters_ = std::make_unique<ParameterServices>(controls, full);
  parameters_->set_timeout(service_timeout_);
  std::string err;
  if (!parameters_->attach(host_.get(), &err)) throw PluginError("parameter services: " + err);
  if (!node_->announce(&err) && logger_) logger_->warn(instance_ + ": " + err);
}

void Ros2Node::start() {
  if (!host_) return;
  std::string err;
  if (!node_->announce(&err) && logger_) logger_->warn(instance_ + ": " + err);
  host_->start();
}

void Ros2Node::stop() {
  if (host_) host_->stop();
}

bool Ros2Node::finished(std::string* reason) const {
  if (managed_) return managed_->end_run && managed_->end_run(reason);
  if (!lc_ || lc_->state() != kStateFinalized) return false;
  if (reason) *reason = "lifecycle shutdown";
  return true;
}

void Ros2Node::append_metrics(std::vector<Metric>* m) const {
  if (!host_) return;
  std::uint64_t received = 0, answered = 0, dropped = 0, timeouts = 0, undecodable = 0;
  for (const auto* s : host_->servers()) {
    const ServiceCounters c = s->counters();
    received += c.received;
    answered += c.answered;
    dropped += c.dropped_full;
    timeouts += c.reply_timeouts;
    undecodable += c.undecodable;
  }
  m->push_back({"ros2_requests_received", static_cast<double>(received)});
  m->push_back({"ros2_replies_sent", static_cast<double>(answered)});
  m->push_back({"ros2_requests_dropped_queue_full", static_cast<double>(dropped)});
  m->push_back({"ros2_reply_timeouts", static_cast<double>(timeouts)});
  m->push_back({"ros2_requests_undecodable", static_cast<double>(undecodable)});
  if (parameters_) {
    m->push_back({"ros2_parameter_sets_accepted", static_cast<double>(parameters_->sets_accepted())});
    m->push_back({"ros2_parameter_sets_refused", static_cast<double>(parameters_->sets_refused())});
  }
  if (fp_) {
    m->push_back({"follow_path_goals_accepted", static_cast<double>(fp_->goals_accepted())});
    m->push_back({"follow_path_goals_rejected", static_cast<double>(fp_->goals_rejected())});
    m->push_back({"follow_path_goals_invalid", static_cast<double>(fp_->goals_invalid())});
    m->push_back({"follow_path_goals_succeeded", static_cast<double>(fp_->goals_succeeded())});
  }
  if (lc_view_) {
    m->push_back({"ros2_lifecycle_state", static_cast<double>(lc_view_->state())});
    m->push_back({"ros2_lifecycle_refused", static_cast<double>(lc_view_->transitions_refused())});
    m->push_back({"ros2_bond_heartbeats", static_cast<double>(lc_view_->heartbeats())});
  }
}

}  // namespace dds
}  // namespace mppi
