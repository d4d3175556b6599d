// ros2_follow_path.cpp - see mppi/dds/ros2_follow_path.hpp.
#include "mppi/dds/ros2_follow_path.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mppi/log_text.hpp"

namespace mppi {
namespace dds {

namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double dist_xy(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

// A leading '/' of a frame name is dropped (tf2 does).
std::string strip_slash(const std::string& f) { return !f.empty() && f[0] == '/' ? f.substr(1) : f; }

}  // namespace

bool poses_in_frame(const nav_msgs::msg::dds_::Path_& path, const std::string& target, const tf::TfBuffer* tf,
                    std::vector<Pose>* out, std::string* why) {
  out->clear();
  out->reserve(path.poses().size());
  const std::string to = strip_slash(target);
  const double path_t = stamp_valid(path.header().stamp()) ? from_wire(path.header().stamp()).seconds() : 0.0;
  // Consecutive poses share frame and time as a rule: one lookup for each run of them.
  std::string last_frame;
  double last_t = -1.0;
  tf::Transform T;
  for (std::size_t i = 0; i < path.poses().size(); ++i) {
    const auto& ps = path.poses()[i];
    const std::string from =
        strip_slash(ps.header().frame_id().empty() ? path.header().frame_id() : ps.header().frame_id());
    const double pose_t = stamp_valid(ps.header().stamp()) ? from_wire(ps.header().stamp()).seconds() : 0.0;
    const double t = pose_t != 0.0 ? pose_t : path_t;
    if (i == 0 || from != last_frame || t != last_t) {
      if (from == to) {
        T = tf::Transform::identity();
      } else {
        const std::string at = t == 0.0 ? std::string("the latest time") : fmt::format("{:.3f} s", t);
        if (from.empty()) {
          *why = fmt::format("pose {} has no frame (neither its header nor the path's names one); the controller "
                             "works in '{}'", i, to);
          return false;
        }
        if (!tf) {
          *why = fmt::format("frame '{}' cannot be brought into '{}' (pose {}): tf is off (set tf: true or send "
                             "paths in '{}')", log_text(from), to, i, to);
          return false;
        }
        std::string tf_why;
        if (!tf->lookup(to, from, t, &T, &tf_why)) {
          *why = fmt::format("frame '{}' cannot be brought into '{}' (pose {} at {}): {}", log_text(from), to, i, at,
                             log_text(tf_why, 240));
          return false;
        }
      }
      last_frame = from;
      last_t = t;
    }
    const auto& p = ps.pose().position();
    const auto& q = ps.pose().orientation();
    tf::Transform P;
    P.translation = {p.x(), p.y(), p.z()};
    P.rotation = unit_quaternion(q.x(), q.y(), q.z(), q.w());
    const tf::Transform G = T * P;
    Pose pose;
    pose.position = G.translation;
    pose.orientation = G.rotation;
    out->push_back(pose);
  }
  return true;
}

bool follow_path_check(const nav_msgs::msg::dds_::Path_& path, const std::string& frame_id, std::vector<Pose>* out,
                       std::uint16_t* code, std::string* why, const tf::TfBuffer* tf) {
  out->clear();
  if (path.poses().empty()) {
    *code = kFollowPathInvalidPath;
    *why = "the path is empty";
    return false;
  }
  if (!stamp_valid(path.header().stamp())) {
    *code = kFollowPathInvalidPath;
    *why = fmt::format("the path's header has an invalid stamp (nanosec {} is not below 1e9)",
                       path.header().stamp().nanosec());
    return false;
  }
  double last_stamp = -1.0;
  for (std::size_t i = 0; i < path.poses().size(); ++i) {
    const auto& ps = path.poses()[i];
    const auto& p = ps.pose().position();
    const auto& q = ps.pose().orientation();
    for (double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()})
      if (!finite_bits(v)) {
        *code = kFollowPathInvalidPath;
        *why = fmt::format("pose {} of {} is not finite", i, path.poses().size());
        return false;
      }
    if (!stamp_valid(ps.header().stamp())) {
      *code = kFollowPathInvalidPath;
      *why = fmt::format("pose {} has an invalid stamp (nanosec {} is not below 1e9)", i,
                         ps.header().stamp().nanosec());
      return false;
    }
    const double t = from_wire(ps.header().stamp()).seconds();
    if (t != 0.0) {  // unstamped poses (0) are common: only stamped ones must not go back
      if (t < last_stamp) {
        *code = kFollowPathInvalidPath;
        *why = fmt::format("pose {} is stamped {:.9g} s, before pose {} ({:.9g} s): stamps must not decrease", i, t,
                           i - 1, last_stamp);
        return false;
      }
      last_stamp = t;
    }
  }
  if (frame_id.empty()) {  // any frame: the poses as they are
    for (const auto& ps : path.poses()) {
      const auto& p = ps.pose().position();
      const auto& q = ps.pose().orientation();
      Pose pose;
      pose.position = {p.x(), p.y(), p.z()};
      pose.orientation = unit_quaternion(q.x(), q.y(), q.z(), q.w());
      out->push_back(pose);
    }
    return true;
  }
  if (!poses_in_frame(path, frame_id, tf, out, why)) {
    out->clear();
    *code = kFollowPathTfError;
    return false;
  }
  return true;
}

FollowPathServer::FollowPathServer(Options o, std::function<bool()> may_command,
                                   std::function<void(const std::vector<Pose>&)> hand_path)
    : o_(std::move(o)), may_command_(std::move(may_command)), hand_path_(std::move(hand_path)),
      server_(o_.name, Server::Callbacks{
                           [this](const GoalId&, const Server::Goal&) { return !may_command_ || may_command_(); },
                           [this](const GoalId& id, const Server::Goal& g) { accepted(id, g); },
                           [](const GoalId&) { return true; }}) {}

bool FollowPathServer::attach(ServiceHost* host, std::string* error) {
  if (!server_.attach(host, error)) return false;
  host->add_periodic(o_.feedback_period, [this] { tick(); });
  return true;
}

void FollowPathServer::update_pose(double t, const std::array<double, 3>& position) {
  std::lock_guard<std::mutex> lk(pose_mutex_);
  have_pose_ = true;
  pose_t_ = t;
  pose_ = position;
}

void FollowPathServer::end(std::int8_t status, std::uint16_t code, const std::string& why) {
  if (!have_goal_) return;
  Server::Result r;
  r.error_code(code);
  r.error_msg(why);
  server_.finish(goal_, status, r);
  if (status == kGoalSucceeded) succeeded_.fetch_add(1);
  have_goal_ = false;
  executing_.store(false);
}

void FollowPathServer::abort_all(std::uint16_t code, const std::string& why) {
  end(kGoalAborted, code, why);
  for (const auto& id : server_.active()) {
    Server::Result r;
    r.error_code(code);
    r.error_msg(why);
    server_.finish(id, kGoalAborted, r);
  }
}

void FollowPathServer::accepted(const GoalId& id, const Server::Goal& goal) {
  // Preemption: the newest goal wins.
  end(kGoalAborted, kFollowPathNone, "preempted by a new goal");
  for (const auto& other : server_.active()) {
    if (other == id) continue;
    Server::Result r;
    r.error_msg("preempted by a new goal");
    server_.finish(other, kGoalAborted, r);
  }
  std::uint16_t code = kFollowPathNone;
  std::string why;
  std::vector<Pose> path;
  if (!follow_path_check(goal.path(), o_.frame_id, &path, &code, &why, o_.tf)) {
    invalid_.fetch_add(1);
    Server::Result r;
    r.error_code(code);
    r.error_msg(why);
    server_.finish(id, kGoalAborted, r);
    return;
  }
  server_.executing(id);
  have_goal_ = true;
  goal_ = id;
  path_ = std::move(path);
  started_ = steady_seconds();
  have_anchor_ = false;
  last_t_ = -1;
  if (hand_path_) hand_path_(path_);
  executing_.store(true);
}

void FollowPathServer::tick() {
  if (!have_goal_) return;
  const double now = steady_seconds();
  if (server_.status(goal_) == kGoalCanceling) {
    end(kGoalCanceled, kFollowPathNone, "canceled");
    return;
  }
  if (o_.timeout > 0 && now - started_ > o_.timeout) {
    end(kGoalAborted, kFollowPathTimedOut, fmt::format("the goal was not reached within {:g} s", o_.timeout));
    return;
  }
  bool have;
  double t;
  std::array<double, 3> p;
  {
    std::lock_guard<std::mutex> lk(pose_mutex_);
    have = have_pose_;
    t = pose_t_;
    p = pose_;
  }
  if (!have) return;
  if (!have_anchor_) {
    have_anchor_ = true;
    anchor_ = p;
    anchor_t_ = now;
  }
  double speed = 0.0;
  if (last_t_ >= 0 && t > last_t_) speed = dist_xy(p, last_) / (t - last_t_);
  if (last_t_ < 0 || t > last_t_) {
    last_t_ = t;
    last_ = p;
  }
  const double to_goal = dist_xy(p, path_.back().position);
  Server::Feedback fb;
  fb.distance_to_goal(static_cast<float>(to_goal));
  fb.speed(static_cast<float>(speed));
  server_.feedback(goal_, fb);
  if (to_goal <= o_.goal_tolerance) {
    end(kGoalSucceeded, kFollowPathNone, "");
    return;
  }
  if (dist_xy(p, anchor_) > o_.progress_radius) {
    anchor_ = p;
    anchor_t_ = now;
  } else if (now - anchor_t_ > o_.progress_time) {
    end(kGoalAborted, kFollowPathNoProgress,
        fmt::format("the robot moved less than {:g} m in {:g} s", o_.progress_radius, o_.progress_time));
  }
}

}  // namespace dds
}  // namespace mppi
