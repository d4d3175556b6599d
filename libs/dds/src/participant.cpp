// participant.cpp - see mppi/dds/participant.hpp.
#include "mppi/dds/participant.hpp"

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

#include "rmw_dds_common/msg/ParticipantEntitiesInfoPubSubTypes.h"

namespace mppi {
namespace dds {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::types::ReturnCode_t;

bool SecurityOptions::operator==(const SecurityOptions& o) const {
  return enabled == o.enabled && identity_ca == o.identity_ca && identity_certificate == o.identity_certificate &&
         private_key == o.private_key && permissions_ca == o.permissions_ca && governance == o.governance &&
         permissions == o.permissions;
}

bool ParticipantOptions::same_settings(const ParticipantOptions& o) const {
  return domain_id == o.domain_id && loopback_only == o.loopback_only && shared_memory == o.shared_memory &&
         interfaces == o.interfaces && peers == o.peers && multicast == o.multicast &&
         profile_file == o.profile_file && security == o.security;
}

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

Gid Participant::gid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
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

// The shared participants, by domain id (Participant::shared).
std::mutex g_shared_mutex;
std::map<int, std::weak_ptr<Participant>> g_shared;

}  // namespace

std::shared_ptr<Participant> Participant::create(const ParticipantOptions& o, const std::string& name,
                                                 std::string* error) {
  return make(o, name, error);
}

std::shared_ptr<Participant> Participant::shared(const ParticipantOptions& o, const std::string& name,
                                                 std::string* error) {
  std::lock_guard<std::mutex> lk(g_shared_mutex);
  if (auto p = g_shared[o.domain_id].lock()) {
    if (!p->options().same_settings(o)) {
      *error = "domain " + std::to_string(o.domain_id) +
               " already has this process's participant with other network or security settings "
               "(one participant per process and domain: give every piece the same settings)";
      return nullptr;
    }
    return p;
  }
  auto p = make(o, name, error);
  if (p) g_shared[o.domain_id] = p;
  return p;
}

std::shared_ptr<Participant> Participant::make(const ParticipantOptions& o, const std::string& name,
                                               std::string* error) {
  std::shared_ptr<Participant> node(new Participant());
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
  qos.name(name);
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
  node->discovery_writer_ = node->make_writer(
      -1, "ros_discovery_info", new rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType(), dq, error);
  if (!node->discovery_writer_) return nullptr;
  return node;
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
}

int Participant::node_count() const {
  std::lock_guard<std::mutex> lk(mutex_);
  return static_cast<int>(nodes_.size());
}

fdds::Topic* Participant::topic_for(const std::string& dds_topic, fdds::TopicDataType* type, std::string* error) {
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

int Participant::attach(const std::string& name, const std::string& node_namespace) {
  std::lock_guard<std::mutex> lk(mutex_);
  const int id = next_node_++;
  NodeEntry& e = nodes_[id];
  e.name = name;
  e.node_namespace = node_namespace;
  return id;
}

void Participant::detach(int node) {
  std::lock_guard<std::mutex> lk(mutex_);
  auto it = nodes_.find(node);
  if (it == nodes_.end()) return;
  for (auto* r : it->second.readers) subscriber_->delete_datareader(r);
  for (auto* w : it->second.writers) publisher_->delete_datawriter(w);
  nodes_.erase(it);
  // The nodes that stay are announced without the one that left.
  std::string ignored;
  if (!nodes_.empty()) announce_locked(&ignored);
}

fdds::DataWriter* Participant::make_writer(int node, const std::string& dds_topic, fdds::TopicDataType* type,
                                           const QosSpec& q, std::string* error,
                                           fdds::DataWriterListener* listener) {
  std::lock_guard<std::mutex> lk(mutex_);
  fdds::Topic* t = topic_for(dds_topic, type, error);
  if (!t) return nullptr;
  fdds::DataWriterQos wq = publisher_->get_default_datawriter_qos();
  wq.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  wq.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = q.depth;
  // Publishing from the caller's own thread: synchronous, no extra Fast DDS thread.
  wq.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  fdds::DataWriter* w = listener ? publisher_->create_datawriter(t, wq, listener, fdds::StatusMask::publication_matched())
                                 : publisher_->create_datawriter(t, wq);
  if (!w) {
    *error = "could not create a writer on '" + dds_topic + "'";
    return nullptr;
  }
  auto it = nodes_.find(node);
  if (it != nodes_.end()) it->second.writers.push_back(w);
  return w;
}

fdds::DataReader* Participant::make_reader(int node, const std::string& dds_topic, fdds::TopicDataType* type,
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
  auto it = nodes_.find(node);
  if (it != nodes_.end()) it->second.readers.push_back(r);
  return r;
}

void Participant::remove(int node, fdds::DataReader* r) {
  std::lock_guard<std::mutex> lk(mutex_);
  auto n = nodes_.find(node);
  if (n == nodes_.end()) return;
  auto& v = n->second.readers;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (*it == r) { v.erase(it); subscriber_->delete_datareader(r); return; }
  }
}

void Participant::remove(int node, fdds::DataWriter* w) {
  std::lock_guard<std::mutex> lk(mutex_);
  auto n = nodes_.find(node);
  if (n == nodes_.end()) return;
  auto& v = n->second.writers;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (*it == w) { v.erase(it); publisher_->delete_datawriter(w); return; }
  }
}

bool Participant::announce(std::string* error) {
  std::lock_guard<std::mutex> lk(mutex_);
  return announce_locked(error);
}

bool Participant::announce_locked(std::string* error) {
  rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_ info;
  auto copy_gid = [](const Gid& g, rmw_dds_common::msg::dds_::Gid_* out) {
    std::copy(g.begin(), g.end(), out->data().begin());
  };
  copy_gid(gid_of(participant_->guid()), &info.gid());
  for (const auto& [id, e] : nodes_) {
    (void)id;
    rmw_dds_common::msg::dds_::NodeEntitiesInfo_ n;
    std::string ns = e.node_namespace;
    if (ns.empty() || ns[0] != '/') ns = "/" + ns;
    while (ns.size() > 1 && ns.back() == '/') ns.pop_back();
    n.node_namespace(ns);
    n.node_name(e.name);
    for (auto* r : e.readers) {
      rmw_dds_common::msg::dds_::Gid_ g;
      copy_gid(gid_of(r->guid()), &g);
      n.reader_gid_seq().push_back(g);
    }
    for (auto* w : e.writers) {
      rmw_dds_common::msg::dds_::Gid_ g;
      copy_gid(gid_of(w->guid()), &g);
      n.writer_gid_seq().push_back(g);
    }
    info.node_entities_info_seq().push_back(n);
  }
  if (!discovery_writer_->write(&info)) {
    *error = "could not publish ros_discovery_info";
    return false;
  }
  return true;
}

// ---- Node --------------------------------------------------------------------
std::unique_ptr<Node> Node::create(const NodeOptions& o, std::string* error) {
  auto host = o.shared_participant ? Participant::shared(o, o.node_name, error)
                                   : Participant::create(o, o.node_name, error);
  if (!host) return nullptr;
  std::unique_ptr<Node> n(new Node());
  n->options_ = o;
  n->host_ = std::move(host);
  n->id_ = n->host_->attach(o.node_name, o.node_namespace);
  return n;
}

std::unique_ptr<Node> Node::attach(std::shared_ptr<Participant> participant, const std::string& name,
                                   const std::string& node_namespace) {
  if (!participant) return nullptr;
  std::unique_ptr<Node> n(new Node());
  static_cast<ParticipantOptions&>(n->options_) = participant->options();
  n->options_.node_name = name;
  n->options_.node_namespace = node_namespace;
  n->host_ = std::move(participant);
  n->id_ = n->host_->attach(name, node_namespace);
  return n;
}

Node::~Node() {
  if (host_) host_->detach(id_);
}

fdds::DataWriter* Node::make_writer_raw(const std::string& dds_topic, fdds::TopicDataType* type, const QosSpec& q,
                                        std::string* error, fdds::DataWriterListener* listener) {
  return host_->make_writer(id_, dds_topic, type, q, error, listener);
}

fdds::DataReader* Node::make_reader_raw(const std::string& dds_topic, fdds::TopicDataType* type, const QosSpec& q,
                                        fdds::DataReaderListener* listener, std::string* error) {
  return host_->make_reader(id_, dds_topic, type, q, listener, error);
}

}  // namespace dds
}  // namespace mppi
