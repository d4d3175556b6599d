// dds_test_util.hpp - helpers for the DDS tests: a vehicle-free test model,
// plugin creation with parameters, a waiting helper and a peer node.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <cstdio>
#include <atomic>
#include <mutex>
#include <vector>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/registry.hpp"
#include "mppi/transport.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace mppi_test {

/// State [x y z vx vy vz] (world position, body velocity), command [a b c d]
/// sent as rotor "speeds" or as force (a, b, c) + torque (d, 0, 0).
class PointDynamics : public mppi::Dynamics {
 public:
  PointDynamics() {
    for (const char* n : {"x", "y", "z", "vx", "vy", "vz"}) xs_.elements.push_back({n, "", ""});
    for (const char* n : {"a", "b", "c", "d"}) us_.elements.push_back({n, "", ""});
  }
  const mppi::VectorSpec& state_spec() const override { return xs_; }
  const mppi::VectorSpec& control_spec() const override { return us_; }
  void step(const mppi::BatchView<const float>&, const mppi::BatchView<const float>&, float,
            const mppi::BatchView<float>&) const override {}
  void nominal_control(float* u) const override { for (int i = 0; i < 4; ++i) u[i] = 1.0f + i; }
  bool state_from_odometry(const mppi::OdometryData& o, float* x, std::string* error) const override {
    if (o.position[2] < -100) { *error = "below the world"; return false; }
    for (int i = 0; i < 3; ++i) x[i] = static_cast<float>(o.position[i]);
    for (int i = 0; i < 3; ++i) x[3 + i] = static_cast<float>(o.linear_velocity[i]);
    return true;
  }
  bool odometry_from_state(const float* x, mppi::OdometryData* o, std::string*) const override {
    for (int i = 0; i < 3; ++i) o->position[i] = x[i];
    for (int i = 0; i < 3; ++i) o->linear_velocity[i] = x[3 + i];
    o->orientation = {0, 0, 0, 1};
    return true;
  }
  bool command_to_actuators(const float* u, mppi::ActuatorsData* out, std::string*) const override {
    out->velocity.assign(u, u + 4);
    out->normalized.clear();
    return true;
  }
  bool command_to_wrench(const float* u, mppi::WrenchData* out, std::string*) const override {
    out->force = {u[0], u[1], u[2]};
    out->torque = {u[3], 0, 0};
    return true;
  }

 private:
  mppi::VectorSpec xs_, us_;
};

class CaptureLogger : public mppi::Logger {
 public:
  void log(Level, const std::string& m) override {
    std::lock_guard<std::mutex> lk(mu_);
    lines_.push_back(m);
  }
  std::size_t longest() {
    std::lock_guard<std::mutex> lk(mu_);
    std::size_t n = 0;
    for (const auto& l : lines_) n = std::max(n, l.size());
    return n;
  }
  bool contains(const std::string& s) {
    std::lock_guard<std::mutex> lk(mu_);
    for (const auto& l : lines_) if (l.find(s) != std::string::npos) return true;
    return false;
  }
 private:
  std::mutex mu_;
  std::vector<std::string> lines_;
};

using Params = std::map<std::string, mppi::ParamValue>;

/// Creates the `dds` transport from the build tree, assigns defaults and the
/// given parameters, and initialises it. Fails the test (null) on error.
inline std::shared_ptr<mppi::Transport> make_dds(const Params& params, const mppi::InitContext& ctx,
                                                 std::string* init_error = nullptr) {
  static mppi::Registry registry;  // keeps the libraries alive for the test
  std::string error;
  auto t = registry.create_as<mppi::Transport>("dds", mppi::PluginKind::kTransport, &error);
  EXPECT_TRUE(t) << error;
  if (!t) return nullptr;
  mppi::ParameterDeclarer d;
  t->declare_parameters(d);
  for (const auto& s : d.specs()) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = d.find(k);
    EXPECT_TRUE(s) << "no parameter " << k;
    if (!s) return nullptr;
    std::string why;
    EXPECT_TRUE(s->IsValid(v, &why)) << k << ": " << why;
    s->assign(v);
  }
  if (!t->init(ctx, &error)) {
    if (init_error) { *init_error = error; return nullptr; }
    ADD_FAILURE() << error;
    return nullptr;
  }
  return t;
}

inline bool wait_until(const std::function<bool()>& pred, double seconds = 10.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

/// Remote endpoints matched now by a writer / a reader (for wait_until before
/// writing: volatile samples written before the match are lost).
inline int matched_count(eprosima::fastdds::dds::DataWriter* w) {
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  w->get_publication_matched_status(st);
  return st.current_count;
}
inline int matched_count(eprosima::fastdds::dds::DataReader* r) {
  eprosima::fastdds::dds::SubscriptionMatchedStatus st;
  r->get_subscription_matched_status(st);
  return st.current_count;
}

inline double metric(const mppi::Transport& t, const std::string& key) {
  for (const auto& m : t.metrics()) if (m.key == key) return m.value;
  ADD_FAILURE() << "no metric " << key;
  return -1;
}

/// A reader listener that keeps the last sample and a count.
template <class Msg>
struct Collector : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  Msg last;
  std::atomic<int> count{0};
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    Msg m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(mu);
      last = m;
      ++count;
    }
  }
  Msg get() { std::lock_guard<std::mutex> lk(mu); return last; }
};

/// The commands (actuator_msgs/Actuators) a test playing the simulator in
/// lock-step receives, by the step they answer (header stamp, to the ms).
struct CommandsByStep : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  std::condition_variable cv;
  std::map<long, std::vector<double>> by_step;  // stamp in ms -> rotor speeds
  static long key(double t) { return std::lround(t * 1000); }
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    actuator_msgs::msg::dds_::Actuators_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(mu);
      by_step[key(mppi::dds::from_wire(m.header().stamp()).seconds())] = m.velocity();
    }
    cv.notify_all();
  }
  /// Waits for the command of the step at t [s]; `seconds` is a safety limit only.
  bool wait_for(double t, double seconds = 10.0) {
    std::unique_lock<std::mutex> lk(mu);
    return cv.wait_for(lk, std::chrono::duration<double>(seconds), [&] { return by_step.count(key(t)) > 0; });
  }
  /// The command of the step at t (empty if none came).
  std::vector<double> at(double t) {
    std::lock_guard<std::mutex> lk(mu);
    const auto it = by_step.find(key(t));
    return it == by_step.end() ? std::vector<double>{} : it->second;
  }
};

/// A sensor_msgs/PointCloud2 of x, y, z FLOAT32 points (one row, frame "world").
inline sensor_msgs::msg::dds_::PointCloud2_ xyz_cloud(const std::vector<std::array<float, 3>>& pts) {
  sensor_msgs::msg::dds_::PointCloud2_ pc;
  pc.header().frame_id("world");
  pc.height(1);
  pc.width(static_cast<std::uint32_t>(pts.size()));
  for (int i = 0; i < 3; ++i) {
    sensor_msgs::msg::dds_::PointField_ f;
    f.name(std::string(1, "xyz"[i]));
    f.offset(4 * i);
    f.datatype(7);  // FLOAT32
    f.count(1);
    pc.fields().push_back(f);
  }
  pc.point_step(12);
  pc.row_step(static_cast<std::uint32_t>(12 * pts.size()));
  pc.data().resize(12 * pts.size());
  if (!pts.empty()) std::memcpy(pc.data().data(), pts.data(), 12 * pts.size());
  return pc;
}

/// A node on a participant of its own: it plays another process.
inline std::unique_ptr<mppi::dds::Node> make_peer(int domain, const std::string& name = "peer",
                                                  const std::string& ns = "") {
  mppi::dds::NodeOptions o;
  o.domain_id = domain;
  o.node_name = name;
  o.node_namespace = ns;
  std::string err;
  auto n = mppi::dds::Node::create(o, &err);
  EXPECT_TRUE(n) << err;
  return n;
}

/// Plays the simulator for an executive whose dds transport runs in lock-step:
/// each step publishes the odometry (unless withheld) and the clock, then waits
/// for the command stamped with that step's time. More endpoints can be made on
/// `node` (map clouds, visualisation readers).
struct LockstepPeer {
  std::unique_ptr<mppi::dds::Node> node;
  eprosima::fastdds::dds::DataWriter* odom = nullptr;
  eprosima::fastdds::dds::DataWriter* clock = nullptr;
  eprosima::fastdds::dds::DataReader* command = nullptr;
  CommandsByStep commands;
  std::string error;

  explicit LockstepPeer(int domain) : node(make_peer(domain, "fake_sim")) {
    if (!node) return;
    const mppi::dds::QosSpec q;
    odom = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", q, &error);
    clock = node->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/clock", q, &error);
    command = node->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", q, &commands,
                                                                                &error);
  }
  bool ok() const { return node && odom && clock && command; }
  /// The controller's readers and its command writer have matched ours (volatile
  /// samples written before are lost).
  bool matched() const { return matched_count(odom) > 0 && matched_count(clock) > 0 && matched_count(command) > 0; }
  /// One step at t [s]: odometry at `position` (if `with_odom`), the clock, then
  /// the wait for that step's command (`seconds` a safety limit). True if it came.
  bool step(double t, bool with_odom = true, std::array<double, 3> position = {0, 0, 1}, double seconds = 10.0) {
    const mppi::Stamp st = mppi::Stamp::from_seconds(t);
    if (with_odom) {
      mppi::OdometryData od;
      od.stamp = st;
      od.position = position;
      nav_msgs::msg::dds_::Odometry_ m;
      mppi::dds::to_wire(od, &m);
      odom->write(&m);
    }
    tick(t);
    return commands.wait_for(st.seconds(), seconds);
  }
  /// The clock alone (e.g. the tick after the last step that ends a run of fixed duration).
  void tick(double t) {
    rosgraph_msgs::msg::dds_::Clock_ ck;
    mppi::dds::to_wire(mppi::Stamp::from_seconds(t), &ck.clock());
    clock->write(&ck);
  }
};

/// A child process started through the shell; its stdout+stderr is collected
/// line by line. The child must end by itself (bounded run time).
class Child {
 public:
  explicit Child(const std::string& command) {
    pipe_ = popen((command + " 2>&1").c_str(), "r");
    if (!pipe_) return;
    reader_ = std::thread([this] {
      char line[4096];
      while (std::fgets(line, sizeof line, pipe_)) {
        std::lock_guard<std::mutex> lk(mu_);
        out_ += line;
      }
    });
  }
  ~Child() { wait(); }
  bool started() const { return pipe_ != nullptr; }
  std::string output() {
    std::lock_guard<std::mutex> lk(mu_);
    return out_;
  }
  bool output_contains(const std::string& s) { return output().find(s) != std::string::npos; }
  /// Waits for the end; returns the exit status (-1 if not started).
  int wait() {
    if (!pipe_) return status_;
    if (reader_.joinable()) reader_.join();
    const int st = pclose(pipe_);
    pipe_ = nullptr;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    return status_;
  }

 private:
  FILE* pipe_ = nullptr;
  std::thread reader_;
  std::mutex mu_;
  std::string out_;
  int status_ = -1;
};

/// Cyclone DDS confined to loopback: lo only, no multicast, unicast peer 127.0.0.1.
inline std::string cyclone_loopback_uri() {
  return "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
         "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
         "</Discovery></Domain></CycloneDDS>";
}

}  // namespace mppi_test
