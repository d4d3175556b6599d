// mppi_dds_probe - one end of the network-namespace test, on mppi_dds's
// Node (NodeOptions: interface whitelist, unicast peers, no multicast, no
// shared memory), as the dds transport uses it.
//   mppi_dds_probe echo    <domain> <own address> <peer address> <seconds>
//       takes actuator_msgs/Actuators on rt/command/motor_speed and answers each
//       with nav_msgs/Odometry on rt/odom whose x = velocity[0]
//   mppi_dds_probe command <domain> <own address> <peer address> <seconds>
//       publishes commands (velocity[0] = 555) until the echo comes back; exit 0 then
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/wire.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"

using namespace mppi::dds;

template <class Msg>
struct Latest : fdds::DataReaderListener {
  std::atomic<int> count{0};
  std::atomic<double> value{0.0};
  std::function<double(const Msg&)> get;
  void on_data_available(fdds::DataReader* r) override {
    Msg m;
    fdds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      value.store(get(m));
      ++count;
    }
  }
};

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: mppi_dds_probe echo|command <domain> <own address> <peer address> <seconds>\n");
    return 2;
  }
  const std::string role = argv[1];
  NodeOptions o;
  o.domain_id = std::atoi(argv[2]);
  o.node_name = "probe_" + role;
  o.loopback_only = false;
  o.shared_memory = false;
  o.multicast = false;
  o.interfaces = {argv[3]};
  o.peers = {argv[4]};
  const double seconds = std::atof(argv[5]);
  std::string err;
  auto node = Node::create(o, &err);
  if (!node) {
    std::fprintf(stderr, "probe: %s\n", err.c_str());
    return 1;
  }
  Latest<actuator_msgs::msg::dds_::Actuators_> cmd;
  cmd.get = [](const actuator_msgs::msg::dds_::Actuators_& m) { return m.velocity().empty() ? -1.0 : m.velocity()[0]; };
  Latest<nav_msgs::msg::dds_::Odometry_> odom;
  odom.get = [](const nav_msgs::msg::dds_::Odometry_& m) { return m.pose().pose().position().x(); };
  fdds::DataWriter* w = nullptr;
  if (role == "echo") {
    w = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &err);
    if (!node->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{}, &cmd, &err)) w = nullptr;
  } else {
    w = node->make_writer<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{}, &err);
    if (!node->make_reader<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &odom, &err)) w = nullptr;
  }
  if (!w) {
    std::fprintf(stderr, "probe: %s\n", err.c_str());
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  int seen = 0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds) {
    if (role == "echo") {
      if (cmd.count.load() > seen) {
        seen = cmd.count.load();
        nav_msgs::msg::dds_::Odometry_ m;
        m.header().frame_id("world");
        m.child_frame_id("base_link");
        m.pose().pose().position().x(cmd.value.load());
        m.pose().pose().orientation().w(1.0);
        w->write(&m);
        std::printf("echo %.1f\n", cmd.value.load());
        std::fflush(stdout);
      }
    } else {
      actuator_msgs::msg::dds_::Actuators_ m;
      m.velocity() = {555.0, 1.0, 2.0, 3.0};
      w->write(&m);
      if (odom.count.load() > 0 && odom.value.load() == 555.0) {
        std::printf("command echoed\n");
        return 0;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (role == "echo") return seen > 0 ? 0 : 3;
  std::printf("no echo within %.1f s\n", seconds);
  return 3;
}
