// mppi/dds/ros2_parameters.hpp - the six ROS 2 parameter services of a node
// (list, describe, get, get_types, set, set_atomically) and
// /parameter_events, over the executive's parameters.
//
// Names: every plugin parameter under its key path ("costs.goal.weight",
// "dynamics.mass", "transport.domain_id"), the controller's settings under
// "controller." ("controller.lambda"): the YAML names, which already are
// ROS 2 dotted names. Types: bool, int, double, string and their lists map to
// the ROS 2 types; a matrix is a string holding its YAML text ("[[1, 0], [0, 1]]").
// Descriptors carry the description (with the unit), the range or choices as
// additional_constraints, a floating-point or integer range when both ends
// are finite, and read_only for every parameter not declared dynamic (the
// controller's settings are all read-only).
//
// set: the value is turned into YAML text and goes through
// RuntimeParameters::set_yaml(), the YAML loader's validation (type, range,
// choices, size) and the plugin's on_parameter_changed(), between two control
// cycles (ExecutiveControls::run_between_cycles()), so the CPU and the CUDA
// backend see it from the next iteration on. A value whose ROS 2 type is not
// the parameter's is refused first (an integer is taken for a double, as YAML
// does). A refused set changes nothing and says why in `reason`.
// set_atomically validates every value first and applies all or none.
// get/get_types of an unknown name give PARAMETER_NOT_SET in its place.
//
// Handlers run on the ServiceHost's thread; reading values waits for the loop too.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/dds/service.hpp"
#include "mppi/executive_controls.hpp"
#include "rcl_interfaces/msg/ParameterEventPubSubTypes.h"
#include "rcl_interfaces/srv/DescribeParametersPubSubTypes.h"
#include "rcl_interfaces/srv/GetParameterTypesPubSubTypes.h"
#include "rcl_interfaces/srv/GetParametersPubSubTypes.h"
#include "rcl_interfaces/srv/ListParametersPubSubTypes.h"
#include "rcl_interfaces/srv/SetParametersAtomicallyPubSubTypes.h"
#include "rcl_interfaces/srv/SetParametersPubSubTypes.h"

namespace mppi {
namespace dds {

namespace rcl = rcl_interfaces::msg::dds_;
namespace rcl_srv = rcl_interfaces::srv::dds_;

/// rcl_interfaces/msg/ParameterType.
enum Ros2ParameterType : std::uint8_t {
  kRosNotSet = 0, kRosBool = 1, kRosInteger = 2, kRosDouble = 3, kRosString = 4, kRosByteArray = 5,
  kRosBoolArray = 6, kRosIntegerArray = 7, kRosDoubleArray = 8, kRosStringArray = 9,
};
std::uint8_t ros2_type(ParamType t);
const char* ros2_type_name(std::uint8_t t);
/// The ROS 2 value of a declared parameter's value.
rcl::ParameterValue_ to_ros2(const ParamSpec& spec, const ParamValue& v);
/// The YAML text of a ROS 2 value for `spec`, or false + why (wrong type).
bool ros2_to_yaml(const ParamSpec& spec, const std::string& name, const rcl::ParameterValue_& v, std::string* yaml,
                  std::string* why);
/// The descriptor of a parameter named `name`.
rcl::ParameterDescriptor_ describe(const ParamSpec& spec, const std::string& name);
/// rclcpp's list_parameters selection: names under one of `prefixes` (all
/// when empty) with at most `depth` further dots (0: any), and their prefixes.
rcl::ListParametersResult_ list_names(const std::vector<std::string>& names, const std::vector<std::string>& prefixes,
                                      std::uint64_t depth);

/// The parameter services of a node, on `host`, over `controls`.
class ParameterServices {
 public:
  ParameterServices(ExecutiveControls* controls, std::string node_full_name);

  /// Makes the six servers and the /parameter_events writer. False + one line.
  bool attach(ServiceHost* host, std::string* error);

  // The handlers (public for tests and the fuzz target: no DDS needed).
  void list(const rcl_srv::ListParameters_Request_& rq, rcl_srv::ListParameters_Response_* out);
  void describe_parameters(const rcl_srv::DescribeParameters_Request_& rq, rcl_srv::DescribeParameters_Response_* out);
  void get(const rcl_srv::GetParameters_Request_& rq, rcl_srv::GetParameters_Response_* out);
  void get_types(const rcl_srv::GetParameterTypes_Request_& rq, rcl_srv::GetParameterTypes_Response_* out);
  void set(const rcl_srv::SetParameters_Request_& rq, rcl_srv::SetParameters_Response_* out);
  void set_atomically(const rcl_srv::SetParametersAtomically_Request_& rq,
                      rcl_srv::SetParametersAtomically_Response_* out);

  std::uint64_t sets_accepted() const { return accepted_.load(); }
  std::uint64_t sets_refused() const { return refused_.load(); }
  /// How long a request waits for the control loop.
  void set_timeout(double s) { timeout_ = s; }

 private:
  struct Found {
    const ParamSpec* spec = nullptr;
    std::string name;
    bool controller = false;  ///< a controller setting (read-only)
  };
  Found find(const std::string& name) const;
  std::vector<std::string> all_names() const;
  /// Checks one assignment without applying it: yaml text, or why not.
  bool check(const rcl::Parameter_& p, std::string* yaml, std::string* why);
  void publish_event(const std::vector<rcl::Parameter_>& changed);

  ExecutiveControls* controls_;
  std::string node_;
  double timeout_ = 2.0;
  fdds::DataWriter* events_ = nullptr;
  std::atomic<std::uint64_t> accepted_{0}, refused_{0};
};

}  // namespace dds
}  // namespace mppi
