// nav2_env.cpp - see nav2_env.hpp.
#include "nav2_env.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "geometry_msgs/msg/TransformStamped.h"
#include "mppi/costmap2d/inflation.hpp"
#include "mppi/costmap2d/map_io.hpp"
#include "mppi/costmap2d/planner.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/tf/tf_buffer.hpp"
#include "nav2_msgs/msg/CostmapPubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace mppi {
namespace apps {

namespace {

geometry_msgs::msg::dds_::TransformStamped_ stamped(const std::string& parent, const std::string& child, double t,
                                                     const tf::Transform& T) {
  geometry_msgs::msg::dds_::TransformStamped_ ts;
  mppi::dds::to_wire(Stamp::from_seconds(t), &ts.header().stamp());
  ts.header().frame_id(parent);
  ts.child_frame_id(child);
  ts.transform().translation().x(T.translation[0]);
  ts.transform().translation().y(T.translation[1]);
  ts.transform().translation().z(T.translation[2]);
  ts.transform().rotation().x(T.rotation[0]);
  ts.transform().rotation().y(T.rotation[1]);
  ts.transform().rotation().z(T.rotation[2]);
  ts.transform().rotation().w(T.rotation[3]);
  return ts;
}

// Nav2's Costmap2DPublisher translation of costs to OccupancyGrid values.
std::int8_t occupancy_of(std::uint8_t c) {
  if (c == 255) return -1;
  if (c == 254) return 100;
  if (c == 253) return 99;
  if (c == 0) return 0;
  return static_cast<std::int8_t>(1 + (97 * (c - 1)) / 251);
}

}  // namespace

Nav2Env::~Nav2Env() {
  if (!node_) return;
  for (auto* w : {tf_, tf_static_, costmap_, grid_, plan_})
    if (w) node_->remove(w);
}

bool Nav2Env::attach(mppi::dds::Node& node, const Nav2EnvOptions& options, const MissionSpec* mission,
                     std::string* error) {
  o_ = options;
  node_ = &node;
  mppi::dds::QosSpec tfq;
  tfq.depth = 100;
  tf_ = node.make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf", tfq, error);
  if (!tf_) return false;
  mppi::dds::QosSpec latched;
  latched.depth = 1;
  latched.transient_local = true;
  tf_static_ = node.make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf_static", latched, error);
  if (!tf_static_) return false;
  {
    tf2_msgs::msg::dds_::TFMessage_ m;
    m.transforms().push_back(stamped(o_.map_frame, o_.odom_frame, 0.0,
                                     tf::Transform::planar(o_.map_to_odom[0], o_.map_to_odom[1], o_.map_to_odom[2])));
    tf_static_->write(&m);
  }
  if (!o_.map_yaml.empty()) {
    costmap2d::Costmap2D raw;
    costmap2d::StaticLayerOptions so;
    if (!costmap2d::load_costmap(o_.map_yaml, so, &raw, error)) return false;
    costmap2d::InflationParams ip;
    ip.inflation_radius = o_.inflation_radius;
    ip.cost_scaling_factor = o_.cost_scaling_factor;
    ip.inscribed_radius = o_.inscribed_radius;
    std::string why;
    if (!ip.validate(&why, raw.resolution())) {
      *error = "nav2 inflation: " + why;
      return false;
    }
    costmap2d::InflationLayer(ip).inflate(raw, &inflated_);
    have_map_ = true;
    costmap_ = node.make_writer<nav2_msgs::msg::dds_::Costmap_PubSubType>("/local_costmap/costmap_raw", latched, error);
    if (!costmap_) return false;
    grid_ = node.make_writer<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>("/local_costmap/costmap", latched, error);
    if (!grid_) return false;
    publish_costmap();
  }
  if (!o_.plan_topic.empty() && mission && !mission->goals.empty()) {
    const auto& s = mission->start_position;
    const auto& g = mission->goals.front().position;
    if (have_map_) {
      costmap2d::PlannerParams pp;
      pp.unknown = costmap2d::UnknownSpace::kForbidden;
      costmap2d::GridPlanner planner(pp);
      std::vector<costmap2d::Pose2> p;
      std::string why;
      if (!planner.plan(inflated_, s[0], s[1], g[0], g[1], &p, &why)) {
        *error = "nav2 plan from the mission start to its first goal: " + why;
        return false;
      }
      for (const auto& q : p) path_.push_back({q.x, q.y, q.yaw});
    } else {
      const double len = std::hypot(g[0] - s[0], g[1] - s[1]), yaw = std::atan2(g[1] - s[1], g[0] - s[0]);
      const int n = std::max(1, static_cast<int>(std::ceil(len / 0.05)));
      for (int k = 0; k <= n; ++k)
        path_.push_back({s[0] + (g[0] - s[0]) * k / n, s[1] + (g[1] - s[1]) * k / n, yaw});
    }
    plan_ = node.make_writer<nav_msgs::msg::dds_::Path_PubSubType>(o_.plan_topic, mppi::dds::QosSpec{}, error);
    if (!plan_) return false;
  }
  return true;
}

void Nav2Env::wait_matched(eprosima::fastdds::dds::DataWriter* w) const {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.match_timeout);
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  while (std::chrono::steady_clock::now() < end) {
    w->get_publication_matched_status(st);
    if (st.current_count > 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Nav2Env::publish_costmap() {
  const auto& m = inflated_;
  nav2_msgs::msg::dds_::Costmap_ c;
  c.header().frame_id(o_.map_frame);
  c.metadata().layer("master");
  c.metadata().resolution(static_cast<float>(m.resolution()));
  c.metadata().size_x(static_cast<std::uint32_t>(m.nx()));
  c.metadata().size_y(static_cast<std::uint32_t>(m.ny()));
  c.metadata().origin().position().x(m.origin_x());
  c.metadata().origin().position().y(m.origin_y());
  c.metadata().origin().orientation().w(1.0);
  c.data().assign(m.data(), m.data() + m.cell_count());
  costmap_->write(&c);
  nav_msgs::msg::dds_::OccupancyGrid_ g;
  g.header().frame_id(o_.map_frame);
  g.info().resolution(static_cast<float>(m.resolution()));
  g.info().width(static_cast<std::uint32_t>(m.nx()));
  g.info().height(static_cast<std::uint32_t>(m.ny()));
  g.info().origin() = c.metadata().origin();
  g.data().resize(m.cell_count());
  for (std::size_t i = 0; i < m.cell_count(); ++i) g.data()[i] = static_cast<std::uint8_t>(occupancy_of(m.data()[i]));
  grid_->write(&g);
}

void Nav2Env::publish_path(double t) {
  nav_msgs::msg::dds_::Path_ p;
  mppi::dds::to_wire(Stamp::from_seconds(t), &p.header().stamp());
  p.header().frame_id(o_.map_frame);
  for (const auto& q : path_) {
    geometry_msgs::msg::dds_::PoseStamped_ ps;
    ps.header() = p.header();
    ps.pose().position().x(q[0]);
    ps.pose().position().y(q[1]);
    ps.pose().orientation().z(std::sin(q[2] / 2));
    ps.pose().orientation().w(std::cos(q[2] / 2));
    p.poses().push_back(ps);
  }
  plan_->write(&p);
}

void Nav2Env::on_step(double t, OdometryData* estimate) {
  if (!static_matched_) {
    // The controller's /tf_static reader first (it gets map -> odom on matching), so that its first
    // odometry rarely comes before the transform (when it does, it is dropped and the repeat taken).
    wait_matched(tf_static_);
    static_matched_ = true;
  }
  if (plan_ && !path_sent_) {
    wait_matched(plan_);  // sent once, when the controller's (volatile) reader is there
    publish_path(t);
    path_sent_ = true;
  }
  if (!estimate) return;
  // The estimate is in the simulator's world (= map) frame: base_link in odom = (map <- odom)^-1 * pose.
  const tf::Transform map_odom = tf::Transform::planar(o_.map_to_odom[0], o_.map_to_odom[1], o_.map_to_odom[2]);
  tf::Transform P;
  P.translation = estimate->position;
  P.rotation = estimate->orientation;
  const tf::Transform O = map_odom.inverse() * P;
  estimate->position = O.translation;
  estimate->orientation = O.rotation;
  estimate->frame_id = o_.odom_frame;
  estimate->child_frame_id = o_.base_frame;
  tf2_msgs::msg::dds_::TFMessage_ m;
  m.transforms().push_back(stamped(o_.odom_frame, o_.base_frame, t, O));
  tf_->write(&m);
}

}  // namespace apps
}  // namespace mppi
