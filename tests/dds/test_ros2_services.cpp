// The ROS 2 service layer (mppi/dds/service.hpp), the parameter services
// (ros2_parameters.hpp) and the lifecycle (ros2_lifecycle.hpp) over Fast DDS
// on loopback: the server and each client on participants of their own,
// clients built from the official definitions (idl/) with the service layer,
// as rclcpp on rmw_fastrtps does it. Bad input: undecodable requests, a flood
// beyond the queue, wrong types, out-of-range and read-only sets, unknown
// names, refused transitions. Domains 140-144.
#include <stdexcept>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "bond/msg/StatusPubSubTypes.h"
#include "dds_test_util.hpp"
#include "lifecycle_msgs/msg/TransitionEventPubSubTypes.h"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/ros2_parameters.hpp"
#include "mppi/dds/service.hpp"
#include "mppi/settings.hpp"

using namespace mppi_test;
using namespace mppi::dds;
namespace srv = rcl_interfaces::srv::dds_;

namespace {

std::unique_ptr<Node> make_node(int domain, const std::string& name, const std::string& ns = "") {
  NodeOptions o;
  o.domain_id = domain;
  o.node_name = name;
  o.node_namespace = ns;
  o.loopback_only = true;
  std::string err;
  auto n = Node::create(o, &err);
  EXPECT_TRUE(n) << err;
  return n;
}

using TypesClient = ServiceClient<srv::GetParameterTypes_Request_PubSubType, srv::GetParameterTypes_Response_PubSubType>;
using TypesServer = ServiceServer<srv::GetParameterTypes_Request_PubSubType, srv::GetParameterTypes_Response_PubSubType>;

srv::GetParameterTypes_Request_ names_request(std::vector<std::string> names) {
  srv::GetParameterTypes_Request_ r;
  r.names(std::move(names));
  return r;
}

// Echo handler: one type per name, the name's length.
bool echo(const RequestId&, const srv::GetParameterTypes_Request_& rq, srv::GetParameterTypes_Response_* out) {
  for (const auto& n : rq.names()) out->types().push_back(static_cast<std::uint8_t>(n.size()));
  return true;
}

/// Writes raw bytes as samples of a type name: a request that does not decode.
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 1024;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* p) override {
    auto* v = static_cast<std::vector<std::uint8_t>*>(data);
    std::copy(v->begin(), v->end(), p->data);
    p->length = static_cast<std::uint32_t>(v->size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void*) override {
    return [] { return 1024u; };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* d) override { delete static_cast<std::vector<std::uint8_t>*>(d); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

}  // namespace

TEST(Ros2Service, TopicNamesFollowRmwFastrtps) {
  EXPECT_EQ(service_topics("", "mppi", "~/get_parameters").request, "rq/mppi/get_parametersRequest");
  EXPECT_EQ(service_topics("/robot1", "mppi", "~/get_parameters").reply, "rr/robot1/mppi/get_parametersReply");
  EXPECT_EQ(service_topics("/robot1", "mppi", "follow_path/_action/send_goal").request,
            "rq/robot1/follow_path/_action/send_goalRequest");
  EXPECT_EQ(service_topics("/robot1", "mppi", "/abs/srv").reply, "rr/abs/srvReply");
}

TEST(Ros2Service, CallsAreAnsweredToTheirOwnClientOnly) {
  auto server_node = make_node(140, "server");
  auto a_node = make_node(140, "client_a");
  auto b_node = make_node(140, "client_b");
  ASSERT_TRUE(server_node && a_node && b_node);
  ServiceHost host(server_node.get());
  std::string err;
  auto* server = host.add_server<srv::GetParameterTypes_Request_PubSubType, srv::GetParameterTypes_Response_PubSubType>(
      "~/get_parameter_types", echo, ServiceOptions(), &err);
  ASSERT_TRUE(server) << err;
  host.start();
  auto a = TypesClient::create(a_node.get(), "/server/get_parameter_types", &err);
  auto b = TypesClient::create(b_node.get(), "/server/get_parameter_types", &err);
  ASSERT_TRUE(a && b) << err;
  ASSERT_TRUE(a->wait_for_service(10) && b->wait_for_service(10));
  // The first call of a client may be repeated (ServiceClient::call_retry).
  srv::GetParameterTypes_Response_ warm;
  ASSERT_TRUE(a->call_retry(names_request({}), &warm, 10, 1.0) && b->call_retry(names_request({}), &warm, 10, 1.0));
  ASSERT_TRUE(wait_until([&] { return a->foreign_replies() >= 1 && b->foreign_replies() >= 1; }));
  ASSERT_TRUE(wait_until([&] {  // every warm-up request answered (a repeated one too)
    const ServiceCounters c = server->counters();
    return c.answered == c.received;
  }));
  const std::uint64_t received0 = server->counters().received, answered0 = server->counters().answered;
  const std::uint64_t foreign_a = a->foreign_replies(), foreign_b = b->foreign_replies();
  const auto ida = a->send(names_request({"abc"}));
  const auto idb = b->send(names_request({"abcdefg", "x"}));
  ASSERT_GE(ida, 0);
  ASSERT_GE(idb, 0);
  srv::GetParameterTypes_Response_ ra, rb;
  ASSERT_TRUE(a->wait(ida, &ra, 10));
  ASSERT_TRUE(b->wait(idb, &rb, 10));
  EXPECT_EQ(ra.types(), std::vector<std::uint8_t>({3}));
  EXPECT_EQ(rb.types(), std::vector<std::uint8_t>({7, 1}));
  // Each client saw the other's reply on the shared reply topic and left it.
  EXPECT_TRUE(wait_until([&] { return a->foreign_replies() > foreign_a && b->foreign_replies() > foreign_b; }));
  const ServiceCounters c = server->counters();
  EXPECT_EQ(c.received - received0, 2u);
  EXPECT_TRUE(wait_until([&] { return server->counters().answered - answered0 == 2u; }));
  EXPECT_EQ(c.dropped_full, 0u);
}

TEST(Ros2Service, DeferredReplyAndUndecodableRequests) {
  auto server_node = make_node(141, "server");
  auto client_node = make_node(141, "client");
  ASSERT_TRUE(server_node && client_node);
  ServiceHost host(server_node.get());
  std::string err;
  std::mutex mu;
  std::vector<RequestId> held;
  auto* server = host.add_server<srv::GetParameterTypes_Request_PubSubType, srv::GetParameterTypes_Response_PubSubType>(
      "~/get_parameter_types",
      [&](const RequestId& id, const srv::GetParameterTypes_Request_& rq, srv::GetParameterTypes_Response_* out) {
        if (rq.names().size() == 1 && rq.names()[0] == "later") {
          std::lock_guard<std::mutex> lk(mu);
          held.push_back(id);
          return false;
        }
        return echo(id, rq, out);
      },
      ServiceOptions(), &err);
  ASSERT_TRUE(server) << err;
  host.start();
  auto client = TypesClient::create(client_node.get(), "/server/get_parameter_types", &err);
  ASSERT_TRUE(client) << err;
  ASSERT_TRUE(client->wait_for_service(10));
  srv::GetParameterTypes_Response_ warm;
  ASSERT_TRUE(client->call_retry(names_request({"ab"}), &warm, 10, 1.0));

  // A request held by the handler is answered when the server says so.
  const auto id = client->send(names_request({"later"}));
  ASSERT_TRUE(wait_until([&] { std::lock_guard<std::mutex> lk(mu); return held.size() == 1; }));
  srv::GetParameterTypes_Response_ r;
  EXPECT_FALSE(client->wait(id, &r, 0.0)) << "not answered yet";
  srv::GetParameterTypes_Response_ late;
  late.types({42});
  const auto id2 = client->send(names_request({"later"}));
  ASSERT_TRUE(wait_until([&] { std::lock_guard<std::mutex> lk(mu); return held.size() == 2; }));
  server->reply(held[1], late);
  ASSERT_TRUE(client->wait(id2, &r, 10));
  EXPECT_EQ(r.types(), std::vector<std::uint8_t>({42}));

  // Bytes that do not decode as the request type: refused and counted, the server goes on.
  auto raw_node = make_node(141, "raw");
  auto* raw = raw_node->make_writer_raw("rq/server/get_parameter_typesRequest",
                                        new RawType("rcl_interfaces::srv::dds_::GetParameterTypes_Request_"),
                                        services_qos(), &err);
  ASSERT_TRUE(raw) << err;
  ASSERT_TRUE(wait_until([&] { return matched_count(raw) >= 1; }));
  // CDR little endian, then a sequence length of 2^31 with nothing after it.
  std::vector<std::uint8_t> garbage = {0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x01};
  ASSERT_TRUE(raw->write(&garbage));
  ASSERT_TRUE(wait_until([&] { return server->counters().undecodable >= 1; }));
  ASSERT_TRUE(client->call(names_request({"ab"}), &r, 10));
  EXPECT_EQ(r.types(), std::vector<std::uint8_t>({2}));
}

TEST(Ros2Service, FloodBeyondTheQueueIsDroppedAndCounted) {
  auto server_node = make_node(142, "server");
  auto client_node = make_node(142, "client");
  ASSERT_TRUE(server_node && client_node);
  ServiceHost host(server_node.get());
  std::string err;
  ServiceOptions o;
  o.queue_capacity = 4;
  auto* server = host.add_server<srv::GetParameterTypes_Request_PubSubType, srv::GetParameterTypes_Response_PubSubType>(
      "~/get_parameter_types", echo, o, &err);
  ASSERT_TRUE(server) << err;
  auto client = TypesClient::create(client_node.get(), "/server/get_parameter_types", &err);
  ASSERT_TRUE(client) << err;
  ASSERT_TRUE(client->wait_for_service(10));
  // The handler thread is not running yet: requests pile up in the queue.
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 20; ++i) {
    const auto rq = names_request({std::string(static_cast<std::size_t>(i + 1), 'x')});
    ids.push_back(client->send(rq));
    // The first request may be lost while the server's reader matches this writer: sent again.
    for (int attempt = 0; i == 0 && attempt < 10 && server->counters().received == 0; ++attempt)
      if (!wait_until([&] { return server->counters().received == 1; }, 1.0)) ids[0] = client->send(rq);
    ASSERT_TRUE(wait_until([&] { return server->counters().received == static_cast<std::uint64_t>(i + 1); }));
  }
  EXPECT_EQ(server->counters().dropped_full, 16u);
  host.start();
  for (int i = 0; i < 4; ++i) {
    srv::GetParameterTypes_Response_ r;
    ASSERT_TRUE(client->wait(ids[i], &r, 10)) << "queued request " << i << " answered " << server->counters().answered << " timeouts " << server->counters().reply_timeouts << " foreign " << client->foreign_replies() << " id " << ids[i];
    EXPECT_EQ(r.types(), std::vector<std::uint8_t>({static_cast<std::uint8_t>(i + 1)}));
  }
  EXPECT_TRUE(wait_until([&] { return server->counters().answered == 4u; }));
  // The service still answers after the flood.
  srv::GetParameterTypes_Response_ r;
  ASSERT_TRUE(client->call(names_request({"abc"}), &r, 10));
  EXPECT_EQ(r.types(), std::vector<std::uint8_t>({3}));
}

// ---- parameter services -------------------------------------------------------
namespace {

/// A plugin with a few parameters of each kind; refuses gain == 7.
class ParamPlugin : public mppi::Plugin {
 public:
  mppi::PluginKind kind() const override { return mppi::PluginKind::kCost; }
  double gain = 1.0;
  int steps = 3;
  std::string mode;
  std::vector<double> weights;
  bool flag = false;
  int changes = 0;

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("gain", &gain, 1.0).range(0.0, 10.0).unit("1/s").dynamic().describe("a gain");
    p.add("steps", &steps, 3).range(1, 100).dynamic().describe("a count");
    p.add("mode", &mode, std::string("a")).choices({"a", "b"}).describe("fixed at start");
    p.add("weights", &weights, std::vector<double>{1, 2, 3}).size(3).at_least(0).dynamic();
    p.add("flag", &flag, false).dynamic();
  }
  bool on_parameter_changed(const std::string& name, std::string* error) override {
    if (name == "gain" && gain == 7.0) {
      *error = "7 is unlucky";
      return false;
    }
    ++changes;
    return true;
  }
};

struct FakeControls : mppi::ExecutiveControls {
  FakeControls() {
    auto d = std::make_unique<mppi::ParameterDeclarer>();
    plugin.declare_parameters(*d);
    for (const auto& s : d->specs()) s->assign(s->default_value);
    params.add("costs.test", "param_plugin", &plugin, std::move(d));
    settings.rollouts = 64;
    settings.declare(controller);
  }
  mppi::RuntimeParameters& parameters() override { return params; }
  const std::vector<std::unique_ptr<mppi::ParamSpec>>& controller_settings() const override {
    return controller.specs();
  }
  bool run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why, double) override {
    ++runs;
    return fn(why);
  }
  ParamPlugin plugin;
  mppi::RuntimeParameters params;
  mppi::ControllerSettings settings;
  mppi::ParameterDeclarer controller;
  std::atomic<int> runs{0};
};

rcl::Parameter_ param(const std::string& name, double v) {
  rcl::Parameter_ p;
  p.name(name);
  p.value().type(kRosDouble);
  p.value().double_value(v);
  return p;
}

}  // namespace

TEST(Ros2Parameters, ServesListDescribeGetAndValidatedSets) {
  FakeControls controls;
  auto server_node = make_node(143, "mppi");
  auto client_node = make_node(143, "ros2cli");
  ASSERT_TRUE(server_node && client_node);
  ServiceHost host(server_node.get());
  ParameterServices services(&controls, "/mppi");
  std::string err;
  ASSERT_TRUE(services.attach(&host, &err)) << err;
  host.start();
  Collector<rcl::ParameterEvent_> events;
  ASSERT_TRUE(client_node->make_reader<rcl::ParameterEvent_PubSubType>("/parameter_events", parameters_qos(), &events,
                                                                       &err)) << err;

  auto list = ServiceClient<srv::ListParameters_Request_PubSubType, srv::ListParameters_Response_PubSubType>::create(
      client_node.get(), "/mppi/list_parameters", &err, parameters_qos());
  auto describe =
      ServiceClient<srv::DescribeParameters_Request_PubSubType, srv::DescribeParameters_Response_PubSubType>::create(
          client_node.get(), "/mppi/describe_parameters", &err, parameters_qos());
  auto get = ServiceClient<srv::GetParameters_Request_PubSubType, srv::GetParameters_Response_PubSubType>::create(
      client_node.get(), "/mppi/get_parameters", &err, parameters_qos());
  auto types = TypesClient::create(client_node.get(), "/mppi/get_parameter_types", &err, parameters_qos());
  auto set = ServiceClient<srv::SetParameters_Request_PubSubType, srv::SetParameters_Response_PubSubType>::create(
      client_node.get(), "/mppi/set_parameters", &err, parameters_qos());
  auto atomic = ServiceClient<srv::SetParametersAtomically_Request_PubSubType,
                              srv::SetParametersAtomically_Response_PubSubType>::create(
      client_node.get(), "/mppi/set_parameters_atomically", &err, parameters_qos());
  ASSERT_TRUE(list && describe && get && types && set && atomic) << err;
  for (bool up : {list->wait_for_service(10), describe->wait_for_service(10), get->wait_for_service(10),
                  types->wait_for_service(10), set->wait_for_service(10), atomic->wait_for_service(10)})
    ASSERT_TRUE(up);
  {  // the first call of each client may be repeated (ServiceClient::call_retry)
    srv::ListParameters_Response_ l;
    srv::DescribeParameters_Response_ d;
    srv::GetParameters_Response_ g;
    srv::GetParameterTypes_Response_ t;
    srv::SetParameters_Response_ s1;
    srv::SetParametersAtomically_Response_ s2;
    ASSERT_TRUE(list->call_retry(srv::ListParameters_Request_(), &l, 10, 1.0));
    ASSERT_TRUE(describe->call_retry(srv::DescribeParameters_Request_(), &d, 10, 1.0));
    ASSERT_TRUE(get->call_retry(srv::GetParameters_Request_(), &g, 10, 1.0));
    ASSERT_TRUE(types->call_retry(srv::GetParameterTypes_Request_(), &t, 10, 1.0));
    ASSERT_TRUE(set->call_retry(srv::SetParameters_Request_(), &s1, 10, 1.0));
    ASSERT_TRUE(atomic->call_retry(srv::SetParametersAtomically_Request_(), &s2, 10, 1.0));
    EXPECT_TRUE(s1.results().empty());
    EXPECT_TRUE(s2.result().successful()) << "an empty atomic set succeeds and changes nothing";
  }

  // list: everything; under a prefix; depth.
  srv::ListParameters_Request_ lq;
  srv::ListParameters_Response_ lr;
  ASSERT_TRUE(list->call(lq, &lr, 10));
  const auto& names = lr.result().names();
  EXPECT_NE(std::find(names.begin(), names.end(), "controller.rollouts"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "costs.test.gain"), names.end());
  lq.prefixes({"costs.test"});
  ASSERT_TRUE(list->call(lq, &lr, 10));
  EXPECT_EQ(lr.result().names(), std::vector<std::string>({"costs.test.gain", "costs.test.steps", "costs.test.mode",
                                                           "costs.test.weights", "costs.test.flag"}));
  EXPECT_EQ(lr.result().prefixes(), std::vector<std::string>({"costs.test"}));
  lq.prefixes({});
  lq.depth(1);  // names with no dot
  ASSERT_TRUE(list->call(lq, &lr, 10));
  EXPECT_TRUE(lr.result().names().empty());

  // describe: type, range, read-only for what is not dynamic.
  srv::DescribeParameters_Request_ dq;
  dq.names({"costs.test.gain", "costs.test.mode", "controller.lambda", "nope"});
  srv::DescribeParameters_Response_ dr;
  ASSERT_TRUE(describe->call(dq, &dr, 10));
  ASSERT_EQ(dr.descriptors().size(), 4u);
  EXPECT_EQ(dr.descriptors()[0].type(), kRosDouble);
  EXPECT_FALSE(dr.descriptors()[0].read_only());
  ASSERT_EQ(dr.descriptors()[0].floating_point_range().size(), 1u);
  EXPECT_EQ(dr.descriptors()[0].floating_point_range()[0].to_value(), 10.0);
  EXPECT_NE(dr.descriptors()[0].description().find("[1/s]"), std::string::npos);
  EXPECT_EQ(dr.descriptors()[1].type(), kRosString);
  EXPECT_TRUE(dr.descriptors()[1].read_only());
  EXPECT_EQ(dr.descriptors()[1].additional_constraints(), "{a, b}");
  EXPECT_TRUE(dr.descriptors()[2].read_only());
  EXPECT_EQ(dr.descriptors()[3].type(), kRosNotSet);

  // get and get_types.
  srv::GetParameters_Request_ gq;
  gq.names({"controller.rollouts", "costs.test.weights", "nope"});
  srv::GetParameters_Response_ gr;
  ASSERT_TRUE(get->call(gq, &gr, 10));
  ASSERT_EQ(gr.values().size(), 3u);
  EXPECT_EQ(gr.values()[0].type(), kRosInteger);
  EXPECT_EQ(gr.values()[0].integer_value(), 64);
  EXPECT_EQ(gr.values()[1].double_array_value(), std::vector<double>({1, 2, 3}));
  EXPECT_EQ(gr.values()[2].type(), kRosNotSet);
  srv::GetParameterTypes_Response_ tr;
  ASSERT_TRUE(types->call(names_request({"costs.test.flag", "costs.test.steps", "x"}), &tr, 10));
  EXPECT_EQ(tr.types(), std::vector<std::uint8_t>({kRosBool, kRosInteger, kRosNotSet}));

  // set: one good, then each kind of refusal; a refused one changes nothing.
  srv::SetParameters_Request_ sq;
  rcl::Parameter_ wrong_type;
  wrong_type.name("costs.test.steps");
  wrong_type.value().type(kRosString);
  wrong_type.value().string_value("5");
  rcl::Parameter_ int_for_double;
  int_for_double.name("costs.test.gain");
  int_for_double.value().type(kRosInteger);
  int_for_double.value().integer_value(4);
  sq.parameters({param("costs.test.gain", 2.5), param("costs.test.gain", 11.0), param("costs.test.mode", 1.0),
                 wrong_type, param("costs.test.gian", 1.0), param("costs.test.gain", std::nan("")),
                 param("costs.test.gain", 7.0), param("controller.lambda", 1.0)});
  srv::SetParameters_Response_ sr;
  ASSERT_TRUE(set->call(sq, &sr, 10));
  ASSERT_EQ(sr.results().size(), 8u);
  EXPECT_TRUE(sr.results()[0].successful()) << sr.results()[0].reason();
  for (std::size_t i = 1; i < 8; ++i) EXPECT_FALSE(sr.results()[i].successful()) << i;
  EXPECT_NE(sr.results()[1].reason().find("costs.test.gain"), std::string::npos) << sr.results()[1].reason();
  EXPECT_NE(sr.results()[2].reason().find("read-only"), std::string::npos) << sr.results()[2].reason();
  EXPECT_NE(sr.results()[3].reason().find("wrong type"), std::string::npos) << sr.results()[3].reason();
  EXPECT_NE(sr.results()[4].reason().find("did you mean 'costs.test.gain'"), std::string::npos) << sr.results()[4].reason();
  EXPECT_NE(sr.results()[5].reason().find("finite"), std::string::npos) << sr.results()[5].reason();
  EXPECT_NE(sr.results()[6].reason().find("7 is unlucky"), std::string::npos) << sr.results()[6].reason();
  EXPECT_NE(sr.results()[7].reason().find("read-only"), std::string::npos) << sr.results()[7].reason();
  EXPECT_EQ(controls.plugin.gain, 2.5) << "the good set applied, the refused ones left it";
  EXPECT_EQ(controls.plugin.mode, "a");
  EXPECT_EQ(controls.plugin.steps, 3);
  ASSERT_TRUE(wait_until([&] { return events.count.load() >= 1; }));
  EXPECT_EQ(events.get().node(), "/mppi");
  ASSERT_EQ(events.get().changed_parameters().size(), 1u);
  EXPECT_EQ(events.get().changed_parameters()[0].value().double_value(), 2.5);
  sq.parameters({int_for_double});
  ASSERT_TRUE(set->call(sq, &sr, 10));
  EXPECT_TRUE(sr.results()[0].successful()) << sr.results()[0].reason();
  EXPECT_EQ(controls.plugin.gain, 4.0);

  // set_atomically: all or nothing (a bad size or a plugin's refusal undoes the rest).
  rcl::Parameter_ w;
  w.name("costs.test.weights");
  w.value().type(kRosDoubleArray);
  w.value().double_array_value({4, 5});
  srv::SetParametersAtomically_Request_ aq;
  aq.parameters({param("costs.test.gain", 3.0), w});
  srv::SetParametersAtomically_Response_ ar;
  ASSERT_TRUE(atomic->call(aq, &ar, 10));
  EXPECT_FALSE(ar.result().successful());
  EXPECT_NE(ar.result().reason().find("costs.test.weights"), std::string::npos) << ar.result().reason();
  EXPECT_EQ(controls.plugin.gain, 4.0);
  w.value().double_array_value({4, 5, 6});
  rcl::Parameter_ f;
  f.name("costs.test.flag");
  f.value().type(kRosBool);
  f.value().bool_value(true);
  aq.parameters({w, f, param("costs.test.gain", 7.0)});
  ASSERT_TRUE(atomic->call(aq, &ar, 10));
  EXPECT_FALSE(ar.result().successful());
  EXPECT_NE(ar.result().reason().find("7 is unlucky"), std::string::npos) << ar.result().reason();
  EXPECT_EQ(controls.plugin.weights, std::vector<double>({1, 2, 3})) << "undone";
  EXPECT_FALSE(controls.plugin.flag) << "undone";
  aq.parameters({w, f});
  ASSERT_TRUE(atomic->call(aq, &ar, 10));
  EXPECT_TRUE(ar.result().successful()) << ar.result().reason();
  EXPECT_EQ(controls.plugin.weights, std::vector<double>({4, 5, 6}));
  EXPECT_TRUE(controls.plugin.flag);
  EXPECT_GT(controls.runs.load(), 0) << "values are read and written through run_between_cycles";
}

TEST(Ros2Lifecycle, TransitionsEventsAndBond) {
  auto server_node = make_node(144, "controller_server");
  auto client_node = make_node(144, "lifecycle_manager");
  ASSERT_TRUE(server_node && client_node);
  ServiceHost host(server_node.get());
  std::vector<std::string> calls;
  std::mutex mu;
  auto hook = [&](const char* n, bool ok) {
    return [&, n, ok](std::string* why) {
      std::lock_guard<std::mutex> lk(mu);
      calls.push_back(n);
      if (!ok) *why = "refused";
      return ok;
    };
  };
  Lifecycle::Hooks hooks;
  hooks.configure = hook("configure", true);
  hooks.activate = hook("activate", true);
  hooks.deactivate = hook("deactivate", true);
  hooks.cleanup = hook("cleanup", true);
  hooks.shutdown = hook("shutdown", true);
  Lifecycle::BondOptions bond;
  bond.heartbeat_period = 0.05;
  Lifecycle lc(hooks, bond);
  std::string err;
  ASSERT_TRUE(lc.attach(&host, &err)) << err;
  host.start();
  Collector<bond::msg::dds_::Status_> bonds;
  Collector<lc::TransitionEvent_> events;
  QosSpec bq;
  bq.depth = 100;
  ASSERT_TRUE(client_node->make_reader<bond::msg::dds_::Status_PubSubType>("bond", bq, &bonds, &err)) << err;
  ASSERT_TRUE(client_node->make_reader<lc::TransitionEvent_PubSubType>("/controller_server/transition_event",
                                                                       services_qos(), &events, &err)) << err;
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      client_node.get(), "/controller_server/change_state", &err);
  auto get = ServiceClient<lc_srv::GetState_Request_PubSubType, lc_srv::GetState_Response_PubSubType>::create(
      client_node.get(), "/controller_server/get_state", &err);
  auto avail = ServiceClient<lc_srv::GetAvailableTransitions_Request_PubSubType,
                             lc_srv::GetAvailableTransitions_Response_PubSubType>::create(
      client_node.get(), "/controller_server/get_available_transitions", &err);
  ASSERT_TRUE(change && get && avail) << err;
  ASSERT_TRUE(change->wait_for_service(10) && get->wait_for_service(10) && avail->wait_for_service(10));
  {  // the first call of each client may be repeated (ServiceClient::call_retry)
    lc_srv::GetState_Response_ s;
    ASSERT_TRUE(get->call_retry(lc_srv::GetState_Request_(), &s, 10, 1.0));
    lc_srv::ChangeState_Request_ early;
    early.transition().id(kTransitionActivate);
    lc_srv::ChangeState_Response_ r;
    ASSERT_TRUE(change->call_retry(early, &r, 10, 1.0));
    EXPECT_FALSE(r.success()) << "activate is not available while unconfigured";
  }
  auto state = [&] {
    lc_srv::GetState_Response_ r;
    EXPECT_TRUE(get->call(lc_srv::GetState_Request_(), &r, 10));
    return r.current_state().id();
  };
  auto request = [&](std::uint8_t id, const std::string& label = "") {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(id);
    rq.transition().label(label);
    lc_srv::ChangeState_Response_ r;
    EXPECT_TRUE(change->call(rq, &r, 10));
    return r.success();
  };
  EXPECT_EQ(state(), kStateUnconfigured);
  lc_srv::GetAvailableTransitions_Response_ ar;
  ASSERT_TRUE(avail->call_retry(lc_srv::GetAvailableTransitions_Request_(), &ar, 10, 1.0));
  ASSERT_EQ(ar.available_transitions().size(), 2u);
  EXPECT_EQ(ar.available_transitions()[0].transition().label(), "configure");
  EXPECT_EQ(ar.available_transitions()[1].transition().label(), "shutdown");

  EXPECT_EQ(state(), kStateUnconfigured);
  EXPECT_GE(lc.transitions_refused(), 1u);
  EXPECT_TRUE(request(kTransitionCreate, "configure")) << "by label";
  EXPECT_EQ(state(), kStateInactive);
  EXPECT_EQ(bonds.count.load(), 0) << "no bond before activation";
  EXPECT_TRUE(request(kTransitionActivate));
  EXPECT_EQ(state(), kStateActive);
  ASSERT_TRUE(wait_until([&] { return bonds.count.load() >= 3; }));
  EXPECT_EQ(bonds.get().id(), "controller_server");
  EXPECT_TRUE(bonds.get().active());
  EXPECT_EQ(bonds.get().instance_id().size(), 36u);
  EXPECT_TRUE(request(kTransitionDeactivate));
  ASSERT_TRUE(wait_until([&] { return !bonds.get().active(); })) << "the bond ends on deactivation";
  EXPECT_TRUE(request(kTransitionCleanup));
  EXPECT_EQ(state(), kStateUnconfigured);
  EXPECT_TRUE(request(kTransitionUnconfiguredShutdown));
  EXPECT_EQ(state(), kStateFinalized);
  EXPECT_FALSE(request(kTransitionConfigure)) << "nothing after finalized";
  // Two events per transition (into the transition state, out of it).
  ASSERT_TRUE(wait_until([&] { return events.count.load() >= 10; }));
  EXPECT_EQ(events.get().goal_state().id(), kStateFinalized);
  std::lock_guard<std::mutex> lk(mu);
  EXPECT_EQ(calls, std::vector<std::string>({"configure", "activate", "deactivate", "cleanup", "shutdown"}));
}

// Error processing as rcl_lifecycle defines it, on the state machine alone (no
// DDS: change() and raise_error() before attach): a hook that throws goes to
// errorprocessing, on_error decides unconfigured or finalized; a refusal
// returns to the start state; an error raised while active or inactive goes
// the same way; in any other state raise_error() does nothing.
TEST(Ros2Lifecycle, ErrorProcessingEndsInUnconfiguredOrFinalized) {
  int errors = 0;
  bool error_ok = true, activate_throws = true;
  Lifecycle::Hooks hooks;
  hooks.configure = [](std::string*) { return true; };
  hooks.activate = [&](std::string* why) {
    if (activate_throws) throw std::runtime_error("plugin 'x' failed on activate");
    *why = "not now";
    return false;
  };
  hooks.error = [&](std::string*) {
    ++errors;
    return error_ok;
  };
  Lifecycle lc(hooks, Lifecycle::BondOptions{0.0, 4.0});
  std::string why;
  ASSERT_TRUE(lc.change(kTransitionConfigure, &why)) << why;
  EXPECT_FALSE(lc.change(kTransitionActivate, &why));
  EXPECT_EQ(why, "plugin 'x' failed on activate");
  EXPECT_EQ(errors, 1);
  EXPECT_EQ(lc.state(), kStateUnconfigured) << "on_error succeeded";
  EXPECT_EQ(lc.last_error(), "plugin 'x' failed on activate");

  ASSERT_TRUE(lc.change(kTransitionConfigure, &why));
  activate_throws = false;  // a refusal: back to inactive, no error processing
  EXPECT_FALSE(lc.change(kTransitionActivate, &why));
  EXPECT_EQ(lc.state(), kStateInactive);
  EXPECT_EQ(errors, 1);

  EXPECT_TRUE(lc.raise_error("the control loop ended"));  // from inactive
  EXPECT_EQ(errors, 2);
  EXPECT_EQ(lc.state(), kStateUnconfigured);
  EXPECT_FALSE(lc.raise_error("again")) << "nothing to process while unconfigured";
  EXPECT_EQ(errors, 2);

  ASSERT_TRUE(lc.change(kTransitionConfigure, &why));
  hooks.activate = nullptr;
  error_ok = false;  // on_error fails: finalized
  activate_throws = true;
  EXPECT_FALSE(lc.change(kTransitionActivate, &why));
  EXPECT_EQ(errors, 3);
  EXPECT_EQ(lc.state(), kStateFinalized);
  EXPECT_FALSE(lc.change(kTransitionConfigure, &why)) << "finalized is the end";
}
