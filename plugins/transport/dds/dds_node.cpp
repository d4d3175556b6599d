// dds_node.cpp - see dds_node.hpp.
#include "dds_node.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rmw_dds_common/msg/ParticipantEntitiesInfoPubSubTypes.h"

namespace mppi {
namespace dds {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::types::ReturnCode_t;

bool parse_reliability(const std::string& word, bool* reliable) {
  if (word == "reliable") { *reliable = true; return true; }
  if (word == "best_effort") { *reliable = false; return true; }
  return false;
}

std::string ros_topic(const std::string& ns, const std::string& name) {
  if (!name.empty() && name[0] == '/') return "rt" + name;
  std::string n = ns;
  while (!n.empty() && n.back() == '/') n.pop_back();
  if (!n.empty() && n[0] != '/') n = "/" + n;
  return "rt" + n + "/" + name;
}

Gid Node::gid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  Gid g{};
  std::memcpy(g.data(), guid.guidPrefix.value, 12);
  std::memcpy(g.data() + 12, guid.entityId.value, 4);
  return g;
}

namespace {

bool file_ok(const std::string& what, const std::string& path, std::string* error) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::is_regular_file(path, ec)) {
    *error = "security." + what + ": file '" + path +
             "' not found (make test files with scripts/make_test_certs.sh)";
    return false;
  }
  return true;
}

std::string file_uri(const std::string& path) {
  return "file://" + std::filesystem::absolute(path).string();
}

Locator_t udp_locator(const std::string& address, std::uint32_t port) {
  Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(loc, address);
  loc.port = port;
  return loc;
}

}  // namespace

std::unique_ptr<Node> Node::create(const NodeOptions& o, std::string* error) {
  std::unique_ptr<Node> node(new Node());
  node->options_ = o;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!o.profile_file.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(o.profile_file, ec)) {
      *error = "profile_file '" + o.profile_file + "' not found (give a Fast DDS XML profiles file or leave it empty)";
      return nullptr;
    }
    if (factory->load_XML_profiles_file(o.profile_file) != ReturnCode_t::RETCODE_OK) {
      *error = "profile_file '" + o.profile_file + "' could not be parsed as Fast DDS XML profiles";
      return nullptr;
    }
  } else {
    factory->load_profiles();
  }
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  qos.name(o.node_name);
  const char enclave[] = "enclave=/;";
  qos.user_data().data_vec().assign(enclave, enclave + sizeof(enclave) - 1);

  if (o.profile_file.empty()) {
    auto& tr = qos.transport();
    tr.use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->maxInitialPeersRange = 32;
    auto& bi = qos.wire_protocol().builtin;
    if (o.loopback_only) {
      udp->interfaceWhiteList.push_back("127.0.0.1");
      // Unicast only: explicit locators (port 0 = the well-known port) keep
      // Fast DDS from adding its multicast defaults.
      bi.metatrafficUnicastLocatorList.push_back(udp_locator("127.0.0.1", 0));
      qos.wire_protocol().default_unicast_locator_list.push_back(udp_locator("127.0.0.1", 0));
      bi.initialPeersList.push_back(udp_locator("127.0.0.1", 0));
    } else {
      for (const auto& a : o.interfaces) udp->interfaceWhiteList.push_back(a);
      if (!o.multicast) {
        for (const auto& a : o.interfaces) {
          bi.metatrafficUnicastLocatorList.push_back(udp_locator(a, 0));
          qos.wire_protocol().default_unicast_locator_list.push_back(udp_locator(a, 0));
        }
        if (o.interfaces.empty()) {
          *error = "multicast off needs at least one interface address";
          return nullptr;
        }
      }
    }
    for (const auto& p : o.peers) bi.initialPeersList.push_back(udp_locator(p, 0));
    tr.user_transports.push_back(udp);
    if (o.shared_memory) {
      tr.user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    }
  }

  if (o.security.enabled) {
    const auto& s = o.security;
    if (!file_ok("identity_ca", s.identity_ca, error) ||
        !file_ok("identity_certificate", s.identity_certificate, error) ||
        !file_ok("private_key", s.private_key, error) || !file_ok("permissions_ca", s.permissions_ca, error) ||
        !file_ok("governance", s.governance, error) || !file_ok("permissions", s.permissions, error)) {
      return nullptr;
    }
    auto& props = qos.properties().properties();
    props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(s.identity_ca));
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(s.identity_certificate));
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(s.private_key));
    props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(s.permissions_ca));
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file_uri(s.governance));
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(s.permissions));
    props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }

  node->participant_ = factory->create_participant(o.domain_id, qos);
  if (!node->participant_) {
    *error = "Fast DDS could not create a participant on domain " + std::to_string(o.domain_id) +
             (o.security.enabled ? " (check the security files: certificates signed by the CAs, permissions "
                                   "subject_name in RFC 2253 order without spaces, signed governance/permissions)"
                                 : " (check the domain id and the profile file)");
    return nullptr;
  }
  node->publisher_ = node->participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  node->subscriber_ = node->participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!node->publisher_ || !node->subscriber_) {
    *error = "Fast DDS could not create a publisher/subscriber";
    return nullptr;
  }
  // ros_discovery_info: reliable, transient local, keep last 1, no "rt/" prefix.
  QosSpec dq;
  dq.reliable = true;
  dq.depth = 1;
  dq.transient_local = true;
  node->discovery_writer_ = node->make_writer_raw(
      "ros_discovery_info", new rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType(), dq, error);
  if (!node->discovery_writer_) return nullptr;
  return node;
}

Node::~Node() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
}

fdds::Topic* Node::topic_for(const std::string& dds_topic, fdds::TopicDataType* type, std::string* error) {
  fdds::TypeSupport ts(type);
  auto it = topics_.find(dds_topic);
  if (it != topics_.end()) {
    if (it->second->get_type_name() != ts.get_type_name()) {
      *error = "topic '" + dds_topic + "' already used with type " + it->second->get_type_name();
      return nullptr;
    }
    return it->second;
  }
  if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK &&
      participant_->find_type(ts.get_type_name()).empty()) {
    *error = "could not register type " + ts.get_type_name();
    return nullptr;
  }
  fdds::Topic* t = participant_->create_topic(dds_topic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) {
    *error = "could not create topic '" + dds_topic + "'";
    return nullptr;
  }
  topics_[dds_topic] = t;
  return t;
}

fdds::DataWriter* Node::make_writer_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                        const QosSpec& q, std::string* error) {
  std::lock_guard<std::mutex> lk(mutex_);
  fdds::Topic* t = topic_for(dds_topic, type, error);
  if (!t) return nullptr;
  fdds::DataWriterQos wq = publisher_->get_default_datawriter_qos();
  wq.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  wq.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = q.depth;
  // Publishing from our own I/O thread: synchronous, no extra Fast DDS thread.
  wq.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  fdds::DataWriter* w = publisher_->create_datawriter(t, wq);
  if (!w) {
    *error = "could not create a writer on '" + dds_topic + "'";
    return nullptr;
  }
  writers_.push_back(w);
  return w;
}

fdds::DataReader* Node::make_reader_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                        const QosSpec& q, fdds::DataReaderListener* listener,
                                        std::string* error) {
  std::lock_guard<std::mutex> lk(mutex_);
  fdds::Topic* t = topic_for(dds_topic, type, error);
  if (!t) return nullptr;
  fdds::DataReaderQos rq = subscriber_->get_default_datareader_qos();
  rq.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  rq.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  rq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  rq.history().depth = q.depth;
  fdds::DataReader* r = subscriber_->create_datareader(t, rq, listener, fdds::StatusMask::data_available());
  if (!r) {
    *error = "could not create a reader on '" + dds_topic + "'";
    return nullptr;
  }
  readers_.push_back(r);
  return r;
}

void Node::remove(fdds::DataReader* r) {
  std::lock_guard<std::mutex> lk(mutex_);
  for (auto it = readers_.begin(); it != readers_.end(); ++it) {
    if (*it == r) { readers_.erase(it); subscriber_->delete_datareader(r); return; }
  }
}
void Node::remove(fdds::DataWriter* w) {
  std::lock_guard<std::mutex> lk(mutex_);
  for (auto it = writers_.begin(); it != writers_.end(); ++it) {
    if (*it == w) { writers_.erase(it); publisher_->delete_datawriter(w); return; }
  }
}

bool Node::announce(std::string* error) {
  std::lock_guard<std::mutex> lk(mutex_);
  rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_ info;
  auto copy_gid = [](const Gid& g, rmw_dds_common::msg::dds_::Gid_* out) {
    std::copy(g.begin(), g.end(), out->data().begin());
  };
  copy_gid(gid_of(participant_->guid()), &info.gid());
  rmw_dds_common::msg::dds_::NodeEntitiesInfo_ n;
  std::string ns = options_.node_namespace;
  if (ns.empty() || ns[0] != '/') ns = "/" + ns;
  while (ns.size() > 1 && ns.back() == '/') ns.pop_back();
  n.node_namespace(ns);
  n.node_name(options_.node_name);
  for (auto* r : readers_) {
    rmw_dds_common::msg::dds_::Gid_ g;
    copy_gid(gid_of(r->guid()), &g);
    n.reader_gid_seq().push_back(g);
  }
  for (auto* w : writers_) {
    if (w == discovery_writer_) continue;
    rmw_dds_common::msg::dds_::Gid_ g;
    copy_gid(gid_of(w->guid()), &g);
    n.writer_gid_seq().push_back(g);
  }
  info.node_entities_info_seq().push_back(n);
  if (!discovery_writer_->write(&info)) {
    *error = "could not publish ros_discovery_info";
    return false;
  }
  return true;
}

// ---- conversions -------------------------------------------------------------
void to_wire(const Stamp& in, builtin_interfaces::msg::dds_::Time_* out) {
  out->sec(in.sec);
  out->nanosec(in.nanosec);
}
Stamp from_wire(const builtin_interfaces::msg::dds_::Time_& in) {
  Stamp s;
  s.sec = in.sec();
  s.nanosec = in.nanosec();
  return s;
}

void to_wire(const OdometryData& in, nav_msgs::msg::dds_::Odometry_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id(in.frame_id);
  out->child_frame_id(in.child_frame_id);
  auto& p = out->pose().pose();
  p.position().x(in.position[0]);
  p.position().y(in.position[1]);
  p.position().z(in.position[2]);
  p.orientation().x(in.orientation[0]);
  p.orientation().y(in.orientation[1]);
  p.orientation().z(in.orientation[2]);
  p.orientation().w(in.orientation[3]);
  auto& t = out->twist().twist();
  t.linear().x(in.linear_velocity[0]);
  t.linear().y(in.linear_velocity[1]);
  t.linear().z(in.linear_velocity[2]);
  t.angular().x(in.angular_velocity[0]);
  t.angular().y(in.angular_velocity[1]);
  t.angular().z(in.angular_velocity[2]);
}

void from_wire(const nav_msgs::msg::dds_::Odometry_& in, OdometryData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  out->child_frame_id = in.child_frame_id();
  const auto& p = in.pose().pose();
  out->position = {p.position().x(), p.position().y(), p.position().z()};
  out->orientation = {p.orientation().x(), p.orientation().y(), p.orientation().z(), p.orientation().w()};
  const auto& t = in.twist().twist();
  out->linear_velocity = {t.linear().x(), t.linear().y(), t.linear().z()};
  out->angular_velocity = {t.angular().x(), t.angular().y(), t.angular().z()};
}

void to_wire(const ActuatorsData& in, actuator_msgs::msg::dds_::Actuators_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id("base_link");
  out->position().clear();
  out->velocity() = in.velocity;
  out->normalized() = in.normalized;
}
void from_wire(const actuator_msgs::msg::dds_::Actuators_& in, ActuatorsData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->velocity = in.velocity();
  out->normalized = in.normalized();
}
void to_wire(const WrenchData& in, geometry_msgs::msg::dds_::WrenchStamped_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id(in.frame_id);
  auto& w = out->wrench();
  w.force().x(in.force[0]);
  w.force().y(in.force[1]);
  w.force().z(in.force[2]);
  w.torque().x(in.torque[0]);
  w.torque().y(in.torque[1]);
  w.torque().z(in.torque[2]);
}
void from_wire(const geometry_msgs::msg::dds_::WrenchStamped_& in, WrenchData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  const auto& w = in.wrench();
  out->force = {w.force().x(), w.force().y(), w.force().z()};
  out->torque = {w.torque().x(), w.torque().y(), w.torque().z()};
}

bool finite_bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return ((b >> 52) & 0x7ff) != 0x7ff;
}

bool odometry_finite(const OdometryData& o, std::string* why) {
  auto all = [](const auto& a) {
    for (double v : a) if (!finite_bits(v)) return false;
    return true;
  };
  if (!all(o.position) || !all(o.orientation) || !all(o.linear_velocity) || !all(o.angular_velocity)) {
    if (why) *why = "NaN or infinite value";
    return false;
  }
  const double n = std::sqrt(o.orientation[0] * o.orientation[0] + o.orientation[1] * o.orientation[1] +
                             o.orientation[2] * o.orientation[2] + o.orientation[3] * o.orientation[3]);
  if (!(n > 0.9 && n < 1.1)) {
    if (why) *why = "quaternion not normalised (norm " + std::to_string(n) + ")";
    return false;
  }
  return true;
}

}  // namespace dds
}  // namespace mppi
