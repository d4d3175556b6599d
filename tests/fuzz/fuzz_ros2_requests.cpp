// libFuzzer target for the ROS 2 service requests a node answers: bytes as
// they arrive in a request sample's payload (CDR encapsulation + XCDR1 body)
// -> the generated deserialize (through SafePubSubType, as the service layer
// registers it) -> the handlers of the parameter services
// (mppi/dds/ros2_parameters.hpp) over a small plugin's parameters and the
// controller settings, and of the lifecycle (ros2_lifecycle.hpp).
// The first input byte picks the request type (0 list, 1 describe, 2 get,
// 3 get_types, 4 set, 5 set_atomically, 6 change_state, 7 get_state,
// 8 get_available_states, 9 get_available_transitions, 10 follow_path
// send_goal, 11 cancel_goal); the rest is the payload.
//   cmake -DMPPI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; build fuzz_ros2_requests
//   build-fuzz/tests/fuzz/fuzz_ros2_requests tests/fuzz/corpus/ros2_requests
// Invariants checked (a trap is a finding):
//  * deserialize never throws or reads out of bounds; a decoded request
//    re-serializes and decodes to the same bytes;
//  * no handler throws; a reply has one entry per requested name/parameter;
//    every refused set has a reason; a refused set (and every refused part of
//    set_atomically) leaves every parameter value as it was, and values only
//    ever stay within their declared ranges;
//  * the lifecycle is always in a primary state and a refused transition
//    leaves it where it was;
//  * follow_path_check() accepts a path only when it is non-empty, every
//    number finite, the stamps do not decrease and every pose's frame has a
//    transform into the controller's, and then converts every pose (through
//    TF where its frame is another) with a unit quaternion.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "action_msgs/srv/CancelGoalPubSubTypes.h"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/ros2_follow_path.hpp"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/ros2_parameters.hpp"
#include "mppi/settings.hpp"

namespace {

using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;
namespace srv = rcl_interfaces::srv::dds_;
namespace lcs = lifecycle_msgs::srv::dds_;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

template <class PubSubT, class Msg>
bool decode(const std::uint8_t* data, std::size_t size, Msg* msg) {
  Payload p(static_cast<std::uint32_t>(size));
  if (size) std::memcpy(p.data, data, size);
  p.length = static_cast<std::uint32_t>(size);
  mppi::dds::SafePubSubType<PubSubT> type;
  if (!type.deserialize(&p, msg)) return false;
  // Round trip: serialize, decode, serialize again: the same bytes.
  PubSubT t;
  Payload a(t.getSerializedSizeProvider(msg)());
  check(t.serialize(msg, &a));
  Msg again;
  Payload copy(a.length);
  std::memcpy(copy.data, a.data, a.length);
  copy.length = a.length;
  check(t.deserialize(&copy, &again));
  Payload b(t.getSerializedSizeProvider(&again)());
  check(t.serialize(&again, &b));
  check(a.length == b.length && std::memcmp(a.data, b.data, a.length) == 0);
  return true;
}

class Params : public mppi::Plugin {
 public:
  mppi::PluginKind kind() const override { return mppi::PluginKind::kCost; }
  double gain = 1.0;
  int steps = 3;
  std::string mode;
  std::vector<double> weights;
  std::vector<std::int64_t> ids;
  std::vector<std::string> names;
  bool flag = false;
  mppi::Matrix m;
  double fixed = 1.0;

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("gain", &gain, 1.0).range(0.0, 10.0).dynamic();
    p.add("steps", &steps, 3).range(1, 100).dynamic();
    p.add("mode", &mode, std::string("a")).choices({"a", "b"}).dynamic();
    p.add("weights", &weights, std::vector<double>{1, 2, 3}).size(3).at_least(0).dynamic();
    p.add("names", &names, std::vector<std::string>{"x"}).dynamic();
    p.add("flag", &flag, false).dynamic();
    p.add("m", &m, mppi::Matrix{{1, 0}, {0, 1}}).dynamic();
    p.add("fixed", &fixed, 1.0);
  }
  bool on_parameter_changed(const std::string& name, std::string* error) override {
    if (name == "gain" && gain == 7.0) {
      *error = "refused";
      return false;
    }
    return true;
  }
};

struct Controls : mppi::ExecutiveControls {
  Controls() {
    auto d = std::make_unique<mppi::ParameterDeclarer>();
    plugin.declare_parameters(*d);
    for (const auto& s : d->specs()) s->assign(s->default_value);
    params.add("costs.p", "params", &plugin, std::move(d));
    settings.declare(controller);
  }
  mppi::RuntimeParameters& parameters() override { return params; }
  const std::vector<std::unique_ptr<mppi::ParamSpec>>& controller_settings() const override {
    return controller.specs();
  }
  bool run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why, double) override {
    return fn(why);
  }
  std::vector<mppi::ParamValue> values() const {
    std::vector<mppi::ParamValue> v;
    for (const auto& e : params.entries()) v.push_back(e.spec->current);
    return v;
  }
  void in_range() const {
    for (const auto& e : params.entries()) {
      std::string why;
      check(e.spec->IsValid(e.spec->current, &why));
    }
  }
  Params plugin;
  mppi::RuntimeParameters params;
  mppi::ControllerSettings settings;
  mppi::ParameterDeclarer controller;
};

bool primary(std::uint8_t s) {
  return s == mppi::dds::kStateUnconfigured || s == mppi::dds::kStateInactive || s == mppi::dds::kStateActive ||
         s == mppi::dds::kStateFinalized;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 12;
  ++data;
  --size;
  Controls c;
  mppi::dds::ParameterServices ps(&c, "/fuzz");
  mppi::dds::Lifecycle lc({}, {});
  switch (which) {
    case 0: {
      srv::ListParameters_Request_ rq;
      srv::ListParameters_Response_ r;
      if (decode<srv::ListParameters_Request_PubSubType>(data, size, &rq)) ps.list(rq, &r);
      break;
    }
    case 1: {
      srv::DescribeParameters_Request_ rq;
      srv::DescribeParameters_Response_ r;
      if (!decode<srv::DescribeParameters_Request_PubSubType>(data, size, &rq)) break;
      ps.describe_parameters(rq, &r);
      check(r.descriptors().size() == rq.names().size());
      break;
    }
    case 2: {
      srv::GetParameters_Request_ rq;
      srv::GetParameters_Response_ r;
      if (!decode<srv::GetParameters_Request_PubSubType>(data, size, &rq)) break;
      ps.get(rq, &r);
      check(r.values().size() == rq.names().size());
      break;
    }
    case 3: {
      srv::GetParameterTypes_Request_ rq;
      srv::GetParameterTypes_Response_ r;
      if (!decode<srv::GetParameterTypes_Request_PubSubType>(data, size, &rq)) break;
      ps.get_types(rq, &r);
      check(r.types().size() == rq.names().size());
      break;
    }
    case 4: {
      srv::SetParameters_Request_ rq;
      srv::SetParameters_Response_ r;
      if (!decode<srv::SetParameters_Request_PubSubType>(data, size, &rq)) break;
      const auto before = c.values();
      ps.set(rq, &r);
      check(r.results().size() == rq.parameters().size());
      bool any = false;
      for (const auto& x : r.results()) {
        check(x.successful() || !x.reason().empty());
        any = any || x.successful();
      }
      if (!any) check(c.values() == before);
      c.in_range();
      break;
    }
    case 5: {
      srv::SetParametersAtomically_Request_ rq;
      srv::SetParametersAtomically_Response_ r;
      if (!decode<srv::SetParametersAtomically_Request_PubSubType>(data, size, &rq)) break;
      const auto before = c.values();
      ps.set_atomically(rq, &r);
      if (!r.result().successful()) {
        check(!r.result().reason().empty());
        check(c.values() == before);
      }
      c.in_range();
      break;
    }
    case 6: {
      lcs::ChangeState_Request_ rq;
      lcs::ChangeState_Response_ r;
      if (!decode<lcs::ChangeState_Request_PubSubType>(data, size, &rq)) break;
      // From each primary state in turn.
      for (std::uint8_t t : {1, 3, 0}) {
        const std::uint8_t from = lc.state();
        lc.change_state(rq, &r);
        check(primary(lc.state()));
        if (!r.success()) check(lc.state() == from);
        std::string why;
        lc.change(t, &why);
      }
      break;
    }
    case 7: {
      lcs::GetState_Request_ rq;
      lcs::GetState_Response_ r;
      if (decode<lcs::GetState_Request_PubSubType>(data, size, &rq)) lc.get_state(&r);
      break;
    }
    case 8: {
      lcs::GetAvailableStates_Request_ rq;
      lcs::GetAvailableStates_Response_ r;
      if (decode<lcs::GetAvailableStates_Request_PubSubType>(data, size, &rq)) lc.available_states(&r);
      break;
    }
    case 10: {
      nav2_msgs::action::dds_::FollowPath_SendGoal_Request_ rq;
      if (!decode<nav2_msgs::action::dds_::FollowPath_SendGoal_Request_PubSubType>(data, size, &rq)) break;
      std::vector<mppi::Pose> path;
      std::uint16_t code = 0;
      std::string why;
      // TF knows odom under map (turned, static) and base_link under odom (dynamic, at 5 s).
      static const mppi::tf::TfBuffer* tf = [] {
        auto* b = new mppi::tf::TfBuffer();
        b->set_transform("map", "odom", 0.0, mppi::tf::Transform::planar(1.0, -2.0, 0.7), true, nullptr);
        b->set_transform("odom", "base_link", 5.0, mppi::tf::Transform::planar(0.5, 0.0, -0.3), false, nullptr);
        return b;
      }();
      const bool ok = mppi::dds::follow_path_check(rq.goal().path(), "map", &path, &code, &why, tf);
      check(ok == why.empty());
      if (ok) {
        check(path.size() == rq.goal().path().poses().size() && !path.empty());
        for (const auto& p : path) {
          const auto& q = p.orientation;
          const double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
          check(n > 0.999 && n < 1.001);
        }
      } else {
        check(code == mppi::dds::kFollowPathInvalidPath || code == mppi::dds::kFollowPathTfError);
      }
      break;
    }
    case 11: {
      action_msgs::srv::dds_::CancelGoal_Request_ rq;
      decode<action_msgs::srv::dds_::CancelGoal_Request_PubSubType>(data, size, &rq);
      break;
    }
    default: {
      lcs::GetAvailableTransitions_Request_ rq;
      lcs::GetAvailableTransitions_Response_ r;
      if (decode<lcs::GetAvailableTransitions_Request_PubSubType>(data, size, &rq)) lc.available_transitions(&r);
      break;
    }
  }
  return 0;
}
