// mppi/dds/participant.hpp - ROS 2-compatible DDS participants and nodes
// (Fast DDS 2.x), shared by the `dds` transport plugin, mppi_sim and the tests.
//
// A Participant is one DomainParticipant with its publisher, subscriber,
// topics and the `ros_discovery_info` writer. Nodes (a ROS 2 name and
// namespace) attach to a participant and make readers and writers on it; the
// participant announces every node attached to it. Participant::shared()
// gives the process one participant per domain, so that the pieces of a
// process (the transport, goal and map inputs, visualisation) attach to it
// instead of each owning a participant; Participant::create() makes a
// private one (a test playing another process, a probe).
//
// What makes it look like ROS 2 on the wire:
//  * topics "rt/<namespace>/<name>" (a name starting with '/' is absolute),
//  * types "pkg::msg::dds_::Name_" (generated from idl/ by fastddsgen), XCDR1,
//  * ROS 2 default QoS (reliable, volatile, keep last 10) unless configured,
//  * participant user data "enclave=/;" and the nodes announced on
//    `ros_discovery_info` (rmw_dds_common/ParticipantEntitiesInfo, reliable,
//    transient local, keep last 1), so `ros2 node list` shows them.
// Network: loopback_only keeps everything on 127.0.0.1 (UDPv4 whitelist,
// unicast discovery to 127.0.0.1, no multicast locators); otherwise the
// configured interface addresses and peers are used. Shared memory on or off.
// Security: DDS-Security builtin plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC).
//
// Threads: every call may come from any thread (one mutex per participant);
// none of them belongs in a control loop's hot path.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fastcdr/exceptions/Exception.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace mppi {
namespace dds {

namespace fdds = eprosima::fastdds::dds;

struct SecurityOptions {
  bool enabled = false;
  std::string identity_ca;           ///< file paths (PEM)
  std::string identity_certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;            ///< signed governance (S/MIME .p7s)
  std::string permissions;           ///< signed permissions (S/MIME .p7s)
  bool operator==(const SecurityOptions& o) const;
};

/// How a participant meets the network.
struct ParticipantOptions {
  int domain_id = 0;
  bool loopback_only = true;         ///< UDPv4 on 127.0.0.1 only, unicast discovery, no multicast
  bool shared_memory = false;        ///< Fast DDS shared-memory transport
  std::vector<std::string> interfaces;  ///< UDPv4 whitelist (addresses) when !loopback_only
  std::vector<std::string> peers;       ///< initial peers (addresses) for unicast discovery
  bool multicast = true;             ///< multicast discovery when !loopback_only
  std::string profile_file;          ///< Fast DDS XML profiles (default participant profile applies)
  SecurityOptions security;
  /// Same domain and the same network and security settings.
  bool same_settings(const ParticipantOptions& o) const;
};

/// A node: its ROS 2 name and namespace, and the participant it attaches to.
struct NodeOptions : ParticipantOptions {
  std::string node_name = "mppi";
  std::string node_namespace = "";   ///< "" or "/a/b"
  /// true: the process's participant of domain_id (Participant::shared());
  /// false: a participant of its own, named node_name.
  bool shared_participant = false;
};

struct QosSpec {
  bool reliable = true;
  int depth = 10;
  bool transient_local = false;
};

/// "best_effort" | "reliable" -> QosSpec.reliable; false on an unknown word.
bool parse_reliability(const std::string& word, bool* reliable);

/// The DDS topic for a ROS 2 topic name in a namespace: "rt/ns/name".
std::string ros_topic(const std::string& node_namespace, const std::string& name);

/// The generated PubSubType with a deserialize that never throws: fastddsgen's
/// code catches only NotEnoughMemoryException, so a sample with a bad CDR
/// encapsulation (BadParamException) or any other decoding error would escape
/// from Fast DDS's reception thread and terminate the process (found by
/// tests/fuzz/fuzz_dds.cpp). Such a sample is refused instead. Used by
/// make_reader and make_writer (a type registered once under its name serves both).
/// Every refused sample is counted (refused(), process-wide per type: Fast
/// DDS drops a sample whose deserialize fails without telling the reader).
template <class PubSubT>
class SafePubSubType final : public PubSubT {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = PubSubT::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      ok = false;
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) refused_counter().fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  /// Samples of this type refused so far in this process.
  static std::uint64_t refused() { return refused_counter().load(std::memory_order_relaxed); }

 private:
  static std::atomic<std::uint64_t>& refused_counter() {
    static std::atomic<std::uint64_t> n{0};
    return n;
  }
};

using Gid = std::array<std::uint8_t, 16>;

class Participant {
 public:
  /// A participant of its own, named `name` (the DDS participant name).
  /// Null + one line in *error on failure (bad profile file, security files, ...).
  static std::shared_ptr<Participant> create(const ParticipantOptions& options, const std::string& name,
                                             std::string* error);
  /// The process's participant of options.domain_id: made (named `name`) by
  /// the first call and returned to every later one while someone holds it;
  /// it goes when its last holder lets go. A call with other network or
  /// security settings for a domain whose participant exists fails (null +
  /// one line: one process, one participant per domain).
  static std::shared_ptr<Participant> shared(const ParticipantOptions& options, const std::string& name,
                                             std::string* error);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const ParticipantOptions& options() const { return options_; }
  fdds::DomainParticipant* get() const { return participant_; }
  /// Publishes every attached node's readers and writers on ros_discovery_info.
  bool announce(std::string* error);
  /// Nodes attached now.
  int node_count() const;

  static Gid gid_of(const eprosima::fastrtps::rtps::GUID_t& guid);

 private:
  friend class Node;
  struct NodeEntry {
    std::string name, node_namespace;
    std::vector<fdds::DataReader*> readers;
    std::vector<fdds::DataWriter*> writers;
  };
  Participant() = default;
  static std::shared_ptr<Participant> make(const ParticipantOptions& options, const std::string& name,
                                           std::string* error);
  fdds::Topic* topic_for(const std::string& dds_topic, fdds::TopicDataType* type, std::string* error);
  int attach(const std::string& name, const std::string& node_namespace);
  void detach(int node);
  fdds::DataWriter* make_writer(int node, const std::string& dds_topic, fdds::TopicDataType* type,
                                const QosSpec& q, std::string* error,
                                fdds::DataWriterListener* listener = nullptr);
  fdds::DataReader* make_reader(int node, const std::string& dds_topic, fdds::TopicDataType* type,
                                const QosSpec& q, fdds::DataReaderListener* listener, std::string* error);
  void remove(int node, fdds::DataReader* r);
  void remove(int node, fdds::DataWriter* w);
  bool announce_locked(std::string* error);

  ParticipantOptions options_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataWriter* discovery_writer_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  std::map<int, NodeEntry> nodes_;  // by attachment order
  int next_node_ = 0;
  mutable std::mutex mutex_;
};

/// A ROS 2 node on a participant. Its readers and writers are deleted with it
/// (delete the node before the listeners it was given).
class Node {
 public:
  /// A node on its own participant or on the process's shared one
  /// (options.shared_participant). Null + one line in *error on failure.
  static std::unique_ptr<Node> create(const NodeOptions& options, std::string* error);
  /// A node named `name` in `node_namespace` on an existing participant.
  static std::unique_ptr<Node> attach(std::shared_ptr<Participant> participant, const std::string& name,
                                      const std::string& node_namespace);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const NodeOptions& options() const { return options_; }
  fdds::DomainParticipant* participant() const { return host_->get(); }
  Participant& host() const { return *host_; }

  /// Writer on "rt/<ns>/<name>" of the type T (fastddsgen PubSubType).
  template <class PubSubT>
  fdds::DataWriter* make_writer(const std::string& name, const QosSpec& q, std::string* error) {
    return make_writer_raw(ros_topic(options_.node_namespace, name), new SafePubSubType<PubSubT>(), q, error);
  }
  template <class PubSubT>
  fdds::DataReader* make_reader(const std::string& name, const QosSpec& q,
                                fdds::DataReaderListener* listener, std::string* error) {
    return make_reader_raw(ros_topic(options_.node_namespace, name), new SafePubSubType<PubSubT>(), q, listener, error);
  }
  /// On a DDS topic name as it is (no "rt/" prefix added); the participant takes `type`.
  /// A writer's listener (optional) hears of its matches from its creation on.
  fdds::DataWriter* make_writer_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                    const QosSpec& q, std::string* error,
                                    fdds::DataWriterListener* listener = nullptr);
  fdds::DataReader* make_reader_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                    const QosSpec& q, fdds::DataReaderListener* listener,
                                    std::string* error);

  /// Publishes the participant's nodes on ros_discovery_info (call after the
  /// readers and writers exist; again whenever they change).
  bool announce(std::string* error) { return host_->announce(error); }

  /// Deletes a reader/writer made by this node (before its listener dies).
  void remove(fdds::DataReader* r) { host_->remove(id_, r); }
  void remove(fdds::DataWriter* w) { host_->remove(id_, w); }

  static Gid gid_of(const eprosima::fastrtps::rtps::GUID_t& guid) { return Participant::gid_of(guid); }

 private:
  Node() = default;
  NodeOptions options_;
  std::shared_ptr<Participant> host_;
  int id_ = -1;
};

}  // namespace dds
}  // namespace mppi
