// dds_node.hpp - a ROS 2-compatible DDS participant (Fast DDS 2.x) shared by
// the `dds` transport plugin, mppi_sim and the tests.
//
// What makes it look like a ROS 2 node on the wire:
//  * topics "rt/<namespace>/<name>" (a name starting with '/' is absolute),
//  * types "pkg::msg::dds_::Name_" (generated from idl/ by fastddsgen), XCDR1,
//  * ROS 2 default QoS (reliable, volatile, keep last 10) unless configured,
//  * participant user data "enclave=/;" and the node announced on
//    `ros_discovery_info` (rmw_dds_common/ParticipantEntitiesInfo, reliable,
//    transient local, keep last 1), so `ros2 node list` shows it.
// Network: loopback_only keeps everything on 127.0.0.1 (UDPv4 whitelist,
// unicast discovery to 127.0.0.1, no multicast locators); otherwise the
// configured interface addresses and peers are used. Shared memory on or off.
// Security: DDS-Security builtin plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC).
#pragma once

#include <array>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastcdr/exceptions/Exception.h>

#include "mppi/types.hpp"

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
};

struct NodeOptions {
  int domain_id = 0;
  std::string node_name = "mppi";
  std::string node_namespace = "";   ///< "" or "/a/b"
  bool loopback_only = true;         ///< UDPv4 on 127.0.0.1 only, unicast discovery, no multicast
  bool shared_memory = false;        ///< Fast DDS shared-memory transport
  std::vector<std::string> interfaces;  ///< UDPv4 whitelist (addresses) when !loopback_only
  std::vector<std::string> peers;       ///< initial peers (addresses) for unicast discovery
  bool multicast = true;             ///< multicast discovery when !loopback_only
  std::string profile_file;          ///< Fast DDS XML profiles (default participant profile applies)
  SecurityOptions security;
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
template <class PubSubT>
class SafePubSubType final : public PubSubT {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return PubSubT::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    } catch (const std::exception&) {
      return false;
    }
  }
};

using Gid = std::array<std::uint8_t, 16>;

class Node {
 public:
  /// Null + one line in *error on failure (bad profile file, security files, ...).
  static std::unique_ptr<Node> create(const NodeOptions& options, std::string* error);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const NodeOptions& options() const { return options_; }
  fdds::DomainParticipant* participant() const { return participant_; }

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
  fdds::DataWriter* make_writer_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                    const QosSpec& q, std::string* error);
  fdds::DataReader* make_reader_raw(const std::string& dds_topic, fdds::TopicDataType* type,
                                    const QosSpec& q, fdds::DataReaderListener* listener,
                                    std::string* error);

  /// Publishes the node's entities on ros_discovery_info (call after the
  /// readers and writers exist; again whenever they change).
  bool announce(std::string* error);

  /// Deletes a reader/writer made by this node (before its listener dies).
  void remove(fdds::DataReader* r);
  void remove(fdds::DataWriter* w);

  static Gid gid_of(const eprosima::fastrtps::rtps::GUID_t& guid);

 private:
  Node() = default;
  fdds::Topic* topic_for(const std::string& dds_topic, fdds::TopicDataType* type, std::string* error);

  NodeOptions options_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  std::vector<fdds::DataWriter*> writers_;
  std::vector<fdds::DataReader*> readers_;
  fdds::DataWriter* discovery_writer_ = nullptr;
  std::mutex mutex_;
};

// ---- conversions between the wire types and the neutral structures ----------
}  // namespace dds
}  // namespace mppi

namespace nav_msgs { namespace msg { namespace dds_ { class Odometry_; } } }
namespace actuator_msgs { namespace msg { namespace dds_ { class Actuators_; } } }
namespace geometry_msgs { namespace msg { namespace dds_ { class WrenchStamped_; class PoseStamped_; } } }
namespace builtin_interfaces { namespace msg { namespace dds_ { class Time_; } } }

namespace mppi {
namespace dds {
void to_wire(const OdometryData& in, nav_msgs::msg::dds_::Odometry_* out);
void from_wire(const nav_msgs::msg::dds_::Odometry_& in, OdometryData* out);
void to_wire(const ActuatorsData& in, actuator_msgs::msg::dds_::Actuators_* out);
void from_wire(const actuator_msgs::msg::dds_::Actuators_& in, ActuatorsData* out);
void to_wire(const WrenchData& in, geometry_msgs::msg::dds_::WrenchStamped_* out);
void from_wire(const geometry_msgs::msg::dds_::WrenchStamped_& in, WrenchData* out);
void to_wire(const Stamp& in, builtin_interfaces::msg::dds_::Time_* out);
Stamp from_wire(const builtin_interfaces::msg::dds_::Time_& in);

/// Checks every number of an Odometry message for NaN/inf (bit pattern, safe
/// under -ffast-math) and the quaternion's norm (within 1 +- 0.1).
bool odometry_finite(const OdometryData& o, std::string* why);
bool finite_bits(double v);

}  // namespace dds
}  // namespace mppi
