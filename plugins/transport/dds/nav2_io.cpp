// nav2_io.cpp - see nav2_io.hpp.
#include "nav2_io.hpp"

#include <algorithm>
#include <cmath>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "geometry_msgs/msg/PolygonStampedPubSubTypes.h"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "geometry_msgs/msg/TwistStampedPubSubTypes.h"
#include "mppi/dds/wire.hpp"
#include "mppi/log_text.hpp"
#include "nav2_msgs/msg/SpeedLimitPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace mppi {
namespace dds {

using eprosima::fastrtps::types::ReturnCode_t;

namespace {

template <class Msg, class Fn>
void take_all(fdds::DataReader* reader, Fn&& fn) {
  Msg msg;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) fn(msg);
}

tf::Transform to_tf(const geometry_msgs::msg::dds_::Transform_& t) {
  tf::Transform r;
  r.translation = {t.translation().x(), t.translation().y(), t.translation().z()};
  r.rotation = {t.rotation().x(), t.rotation().y(), t.rotation().z(), t.rotation().w()};
  return r;
}

std::string fmt3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

}  // namespace

bool path_in_frame(const nav_msgs::msg::dds_::Path_& m, const tf::TfBuffer* tf, const std::string& global_frame,
                   std::size_t max_poses, std::vector<Pose>* out, std::string* why) {
  const std::string& frame = m.header().frame_id();
  if (m.poses().empty()) { *why = "path refused: it is empty"; return false; }
  if (m.poses().size() > max_poses) {
    *why = "path refused: " + std::to_string(m.poses().size()) + " poses, more than max_path_poses " +
           std::to_string(max_poses);
    return false;
  }
  if (!stamp_valid(m.header().stamp())) { *why = "path refused: header.stamp.nanosec is not below 1e9"; return false; }
  if (frame.empty()) { *why = "path refused: header.frame_id is empty"; return false; }
  out->clear();
  double last_stamp = -1e300;
  for (std::size_t k = 0; k < m.poses().size(); ++k) {
    const auto& ps = m.poses()[k];
    const auto& p = ps.pose().position();
    const auto& q = ps.pose().orientation();
    if (!finite_bits(p.x()) || !finite_bits(p.y()) || !finite_bits(p.z()) || !finite_bits(q.x()) ||
        !finite_bits(q.y()) || !finite_bits(q.z()) || !finite_bits(q.w())) {
      *why = "path refused: pose " + std::to_string(k) + " has a NaN or infinite number";
      return false;
    }
    if (!stamp_valid(ps.header().stamp())) {
      *why = "path refused: pose " + std::to_string(k) + " has a stamp with nanosec not below 1e9";
      return false;
    }
    const double st = from_wire(ps.header().stamp()).seconds();
    if (st != 0.0) {
      if (st < last_stamp) {
        *why = "path refused: pose stamps go back at pose " + std::to_string(k) + " (" + fmt3(st) + " s after " +
               fmt3(last_stamp) + " s)";
        return false;
      }
      last_stamp = st;
    }
  }
  // Each pose from its frame (its own, else the path's) at its stamp (else the path's; 0: the latest).
  if (!poses_in_frame(m, global_frame, tf, out, why)) {
    out->clear();
    *why = "path refused: " + *why;
    return false;
  }
  return true;
}

struct Nav2Io::Listeners {
  struct Tf : fdds::DataReaderListener {
    Nav2Io* self = nullptr;
    bool is_static = false;
    void on_data_available(fdds::DataReader* r) override {
      take_all<tf2_msgs::msg::dds_::TFMessage_>(r, [&](const auto& m) { self->on_tf(m, is_static); });
    }
  };
  struct Path : fdds::DataReaderListener {
    Nav2Io* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<nav_msgs::msg::dds_::Path_>(r, [&](const auto& m) { self->on_path(m); });
    }
  };
  struct Limit : fdds::DataReaderListener {
    Nav2Io* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<nav2_msgs::msg::dds_::SpeedLimit_>(r, [&](const auto& m) {
        self->on_speed_limit(m.percentage(), m.speed_limit(), m.header().stamp().nanosec());
      });
    }
  };
  struct Footprint : fdds::DataReaderListener {
    Nav2Io* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<geometry_msgs::msg::dds_::PolygonStamped_>(r, [&](const auto& m) { self->on_footprint(m); });
    }
  };
  Tf tf, tf_static;
  Path path;
  Limit limit;
  Footprint footprint;
};

Nav2Io::Nav2Io() : buffer_(new tf::TfBuffer()), listeners_(new Listeners()) {
  listeners_->tf.self = listeners_->tf_static.self = listeners_->path.self = listeners_->limit.self =
      listeners_->footprint.self = this;
  listeners_->tf_static.is_static = true;
}

Nav2Io::~Nav2Io() { detach(); }

void Nav2Io::declare_parameters(ParameterDeclarer& p) {
  p.add("tf", &tf_, false)
      .describe("resolve the odometry's pose in global_frame through TF (/tf, /tf_static; Nav2: map -> odom -> base_link)");
  p.add("global_frame", &global_frame_, std::string("odom"))
      .describe("the frame the controller works in (Nav2's local costmap global_frame); paths and poses are brought into it");
  p.add("tf_topic", &tf_topic_, std::string("/tf")).describe("tf2_msgs/TFMessage, reliable, volatile, depth 100");
  p.add("tf_static_topic", &tf_static_topic_, std::string("/tf_static"))
      .describe("tf2_msgs/TFMessage, reliable, transient local, depth 100");
  p.add("transform_tolerance", &transform_tolerance_, 0.1).range(0.0, 10.0).unit("s")
      .describe("a transform may be this much older than the odometry, or the path pose, it resolves (Nav2 "
                "transform_tolerance); an older one is stale");
  p.add("tf_cache_time", &tf_cache_time_, 10.0).positive().unit("s").describe("seconds of transforms kept per frame");
  p.add("path_topic", &path_topic_, std::string(""))
      .describe("path in (nav_msgs/Path, any frame TF knows; e.g. plan); empty: off");
  p.add("max_path_poses", &max_path_poses_, 100000).range(1, 10000000).describe("longer paths are refused");
  p.add("speed_limit_topic", &speed_limit_topic_, std::string(""))
      .describe("nav2_msgs/SpeedLimit in (Nav2: speed_limit, depth 10): lowers the optimizer's speed limit "
                "(Reference::speed_limit) and scales the command's bounds; empty: off");
  p.add("footprint_topic", &footprint_topic_, std::string(""))
      .describe("footprint in (geometry_msgs/PolygonStamped; Nav2: /local_costmap/published_footprint); empty: off");
  p.add("transformed_plan_topic", &transformed_plan_topic_, std::string(""))
      .describe("the received path in global_frame out (nav_msgs/Path; Nav2 MPPI: transformed_global_plan); empty: off");
}

bool Nav2Io::validate(std::string* error) const {
  if (tf_ && (tf_topic_.empty() && tf_static_topic_.empty())) {
    *error = "tf is true but tf_topic and tf_static_topic are both empty";
    return false;
  }
  if (global_frame_.empty()) {
    *error = "global_frame must not be empty (Nav2: odom or map)";
    return false;
  }
  return true;
}

void Nav2Io::attach(Node& node, const Dynamics& dyn, const std::string& command_type, const std::string& command_topic,
                    const QosSpec& command_qos, Warn warn) {
  detach();
  node_ = &node;
  warn_ = std::move(warn);
  tf::TfBufferOptions o;
  o.cache_time = tf_cache_time_;
  o.tolerance = transform_tolerance_;
  buffer_ = std::make_unique<tf::TfBuffer>(o);
  std::string err;
  auto need = [&](auto* e) {
    if (!e) throw PluginError(err);
    return e;
  };
  if (is_twist(command_type)) {
    std::string why;
    if (!layout_.from_spec(dyn.control_spec(), &why))
      throw PluginError("command_type '" + command_type + "': " + why);
    lo_.assign(dyn.nu(), 0.f);
    hi_.assign(dyn.nu(), 0.f);
    dyn.control_bounds(lo_.data(), hi_.data());
    stamped_ = command_type == "twist_stamped";
    command_writer_ =
        stamped_ ? need(node.make_writer<geometry_msgs::msg::dds_::TwistStamped_PubSubType>(command_topic, command_qos, &err))
                 : need(node.make_writer<geometry_msgs::msg::dds_::Twist_PubSubType>(command_topic, command_qos, &err));
  }
  if (tf_) {
    QosSpec q;
    q.depth = 100;
    if (!tf_topic_.empty())
      readers_.push_back(need(node.make_reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>(tf_topic_, q, &listeners_->tf, &err)));
    q.transient_local = true;
    if (!tf_static_topic_.empty())
      readers_.push_back(need(node.make_reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>(
          tf_static_topic_, q, &listeners_->tf_static, &err)));
  }
  if (!path_topic_.empty())
    readers_.push_back(need(node.make_reader<nav_msgs::msg::dds_::Path_PubSubType>(path_topic_, QosSpec{}, &listeners_->path, &err)));
  if (!speed_limit_topic_.empty())
    readers_.push_back(need(node.make_reader<nav2_msgs::msg::dds_::SpeedLimit_PubSubType>(
        speed_limit_topic_, QosSpec{}, &listeners_->limit, &err)));
  if (!footprint_topic_.empty()) {
    QosSpec q;  // Nav2 publishes it with the system default (reliable, volatile)
    readers_.push_back(need(node.make_reader<geometry_msgs::msg::dds_::PolygonStamped_PubSubType>(
        footprint_topic_, q, &listeners_->footprint, &err)));
  }
  if (!transformed_plan_topic_.empty())
    plan_writer_ = need(node.make_writer<nav_msgs::msg::dds_::Path_PubSubType>(transformed_plan_topic_, QosSpec{}, &err));
}

void Nav2Io::detach() {
  if (!node_) return;
  for (fdds::DataReader* r : readers_) node_->remove(r);
  readers_.clear();
  for (fdds::DataWriter* w : {command_writer_, plan_writer_})
    if (w) node_->remove(w);
  command_writer_ = plan_writer_ = nullptr;
  node_ = nullptr;
}

bool Nav2Io::write_command(const float* u, double stamp_s) {
  std::array<double, 6> t = layout_.to_twist(u);
  // The speed limit scales the dynamics' bounds of each velocity control.
  const double r = ratio_.load();
  if (r < 1.0) {
    bool limited = false;
    auto clamp = [&](double* v, int i) {
      if (i < 0) return;
      // An unbounded side stays unbounded.
      const double hi = finite_bits(hi_[i]) ? r * hi_[i] : *v, lo = finite_bits(lo_[i]) ? r * lo_[i] : *v;
      const double c = std::min(std::max(*v, lo), hi);
      limited = limited || c != *v;
      *v = c;
    };
    clamp(&t[0], layout_.vx);
    clamp(&t[1], layout_.vy);
    if (layout_.wz >= 0) clamp(&t[5], layout_.wz);
    if (limited) commands_limited_.fetch_add(1);
  }
  geometry_msgs::msg::dds_::Twist_ tw;
  tw.linear().x(t[0]);
  tw.linear().y(t[1]);
  tw.linear().z(t[2]);
  tw.angular().x(t[3]);
  tw.angular().y(t[4]);
  tw.angular().z(t[5]);
  if (!stamped_) return command_writer_->write(&tw);
  geometry_msgs::msg::dds_::TwistStamped_ ts;
  to_wire(Stamp::from_seconds(stamp_s), &ts.header().stamp());
  ts.header().frame_id(frame_of_base_);
  ts.twist() = tw;
  return command_writer_->write(&ts);
}

bool Nav2Io::resolve_pose(OdometryData* od, std::string* why) {
  if (!tf_ || od->frame_id == global_frame_) return true;
  tf::Transform T;
  std::string tf_why;
  if (!buffer_->lookup(global_frame_, od->frame_id, od->stamp.seconds(), &T, &tf_why)) {
    pose_unresolved_.fetch_add(1);
    *why = "no pose in '" + global_frame_ + "': " + tf_why + "; not commanding on this state";
    std::lock_guard<std::mutex> lk(status_mu_);
    tf_status_ = *why;
    return false;
  }
  tf::Transform P;
  P.translation = od->position;
  P.rotation = od->orientation;
  const tf::Transform G = T * P;
  od->position = G.translation;
  od->orientation = G.rotation;
  od->frame_id = global_frame_;
  {
    std::lock_guard<std::mutex> lk(status_mu_);
    tf_status_.clear();
  }
  return true;
}

bool Nav2Io::poll_path(std::vector<Pose>* path) {
  if (!path_slot_.update()) return false;
  *path = path_slot_.front().poses;  // the reference stage's vector keeps its capacity
  return true;
}

std::vector<Metric> Nav2Io::metrics() const {
  return {
      {"nav2_tf_received", static_cast<double>(tf_received_.load())},
      {"nav2_tf_refused", static_cast<double>(tf_refused_.load())},
      {"nav2_pose_unresolved", static_cast<double>(pose_unresolved_.load())},
      {"nav2_paths_received", static_cast<double>(paths_received_.load())},
      {"nav2_paths_refused", static_cast<double>(paths_refused_.load())},
      {"nav2_speed_limits_received", static_cast<double>(limits_received_.load())},
      {"nav2_speed_limits_refused", static_cast<double>(limits_refused_.load())},
      {"nav2_speed_limit_ratio", ratio_.load()},
      {"nav2_speed_limit", limit_mps_.load()},
      {"nav2_commands_limited", static_cast<double>(commands_limited_.load())},
      {"nav2_footprints_received", static_cast<double>(footprints_received_.load())},
      {"nav2_footprints_refused", static_cast<double>(footprints_refused_.load())},
      {"nav2_footprint_radius", footprint_radius_.load()},
  };
}

std::string Nav2Io::tf_status() const {
  std::lock_guard<std::mutex> lk(status_mu_);
  return tf_status_;
}

void Nav2Io::on_tf(const tf2_msgs::msg::dds_::TFMessage_& m, bool is_static) {
  for (const auto& ts : m.transforms()) {
    tf_received_.fetch_add(1);
    std::string why;
    if (!stamp_valid(ts.header().stamp())) {
      tf_refused_.fetch_add(1);
      warn(&tf_refused_, "transform " + log_text(ts.header().frame_id()) + " -> " + log_text(ts.child_frame_id()) +
                             " refused: header.stamp.nanosec is not below 1e9");
      continue;
    }
    if (!buffer_->set_transform(ts.header().frame_id(), ts.child_frame_id(), from_wire(ts.header().stamp()).seconds(),
                                to_tf(ts.transform()), is_static, &why)) {
      tf_refused_.fetch_add(1);
      warn(&tf_refused_, log_text(why, 300));
    }
  }
}

void Nav2Io::on_path(const nav_msgs::msg::dds_::Path_& m) {
  paths_received_.fetch_add(1);
  std::string why;
  PathBuf& b = path_slot_.back();
  if (!path_in_frame(m, tf_ ? buffer_.get() : nullptr, global_frame_, static_cast<std::size_t>(max_path_poses_),
                     &b.poses, &why)) {
    paths_refused_.fetch_add(1);
    warn(&paths_refused_, why);
    return;
  }
  if (plan_writer_) {
    nav_msgs::msg::dds_::Path_ out;
    out.header().stamp(m.header().stamp());
    out.header().frame_id(global_frame_);
    for (const Pose& p : b.poses) {
      geometry_msgs::msg::dds_::PoseStamped_ ps;
      ps.header() = out.header();
      ps.pose().position().x(p.position[0]);
      ps.pose().position().y(p.position[1]);
      ps.pose().position().z(p.position[2]);
      ps.pose().orientation().x(p.orientation[0]);
      ps.pose().orientation().y(p.orientation[1]);
      ps.pose().orientation().z(p.orientation[2]);
      ps.pose().orientation().w(p.orientation[3]);
      out.poses().push_back(ps);
    }
    plan_writer_->write(&out);
  }
  path_slot_.publish();
}

void Nav2Io::on_speed_limit(bool percentage, double limit, std::uint32_t nanosec) {
  limits_received_.fetch_add(1);
  if (nanosec >= 1000000000u || !finite_bits(limit) || limit < 0) {
    limits_refused_.fetch_add(1);
    warn(&limits_refused_, "speed limit refused: " + std::string(nanosec >= 1000000000u ? "bad stamp" : "value ") +
                               (nanosec >= 1000000000u ? "" : std::to_string(limit)) +
                               " (needs a finite value >= 0; 0 means no limit)");
    return;
  }
  // Nav2's meaning: 0 = no limit; percent of the maximum speed, or m/s
  // (relative to the largest forward bound of the command). The optimizer
  // gets it in m/s (the Reference's speed limit, through speed_limit()).
  const double vmax = layout_.vx >= 0 && !hi_.empty() ? hi_[layout_.vx] : 0.0;
  const bool have_vmax = vmax > 0 && finite_bits(vmax);
  double r = 1.0;
  if (limit > 0) {
    if (!have_vmax) {
      limits_refused_.fetch_add(1);
      warn(&limits_refused_, "speed limit refused: it needs a finite positive vx bound in the dynamics (the "
                             "maximum speed a percentage or m/s is taken against; a twist command_type)");
      return;
    }
    r = percentage ? limit / 100.0 : limit / vmax;
  }
  r = std::min(1.0, r);
  ratio_.store(r);
  limit_mps_.store(r < 1.0 ? r * vmax : 0.0);  // at or above the maximum: no limit
}

void Nav2Io::on_footprint(const geometry_msgs::msg::dds_::PolygonStamped_& m) {
  footprints_received_.fetch_add(1);
  const auto& pts = m.polygon().points();
  // Nav2 publishes the footprint placed at the robot's pose: the radius is
  // measured from the points' centroid.
  double r = 0, cx = 0, cy = 0;
  bool ok = !pts.empty();
  for (const auto& p : pts) {
    if (!finite_bits(p.x()) || !finite_bits(p.y()) || !finite_bits(p.z())) ok = false;
    cx += p.x();
    cy += p.y();
  }
  if (ok) {
    cx /= static_cast<double>(pts.size());
    cy /= static_cast<double>(pts.size());
    for (const auto& p : pts) r = std::max(r, std::hypot(p.x() - cx, p.y() - cy));
  }
  if (!ok) {
    footprints_refused_.fetch_add(1);
    warn(&footprints_refused_, "footprint refused: empty, or a NaN or infinite point");
    return;
  }
  footprint_radius_.store(r);
}

}  // namespace dds
}  // namespace mppi
