// The live view: mppi_run's Foxglove WebSocket server checked with the
// official client (@foxglove/ws-protocol through tests/node/ws_check.mjs),
// which decodes odometry that must match the run's trajectory.csv, while it
// also sends garbage; the server alone with a plain HTTP request, a slow
// client (bounded queue), and the configuration's refusals (port in use, an
// address that is not loopback). Loopback only, port 0 (any free port).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mppi/foxglove/server.hpp"
#include "observability/node_tools.hpp"

extern char** environ;
namespace fs = std::filesystem;
using nlohmann::json;
using mppi_test::quote;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "observability_out" / ("live_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all = {MPPI_RUN_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, MPPI_RUN_EXE, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}
int wait_for(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
/// The URL mppi_run logs for its live view (waits at most 60 s); "" if none.
std::string wait_for_url(const fs::path& log) {
  const std::regex re("ws://127\\.0\\.0\\.1:[0-9]+");
  for (int i = 0; i < 6000; ++i) {
    std::smatch m;
    const std::string s = slurp(log);
    if (std::regex_search(s, m, re)) return m.str();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "";
}

fs::path pipeline(const fs::path& dir, const std::string& foxglove, double goal_x = 1e4) {
  std::ostringstream s;
  s << "controller: {rollouts: 64, horizon: 20, dt: 0.05, rate: 20, lambda: 1.0, nu: 1000, tail_init: zero, "
       "threads: 1, seed: 3, visualize_rollouts: 4}\n"
       "dynamics: {plugin: double_integrator, params: {dims: 3}}\n"
       "sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}\n"
       "smoother: {plugin: none}\n"
       "costs:\n"
       "  - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}\n"
       "transport: {plugin: model_sim, params: {delay: 0.02}}\n"
       "mission: {start: [0, 0, 0], goals: [["
    << goal_x << ", 1, 0.5]], goal_tolerance: 0.3, max_speed: 2.0, timeout: 100000}\n"
    << "reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}\n"
    << "run:\n  plots: false\n  record: none\n  foxglove: " << foxglove << "\n";
  const fs::path f = dir / "pipeline.yaml";
  std::ofstream(f) << s.str();
  return f;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& n) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == n) return static_cast<int>(i);
    return -1;
  }
};
Csv read_csv(const fs::path& f) {
  Csv c;
  std::ifstream in(f);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream s(l);
    std::string x;
    while (std::getline(s, x, ',')) out.push_back(x);
    return out;
  };
  if (std::getline(in, line)) c.header = split(line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    for (const auto& x : split(line)) row.push_back(std::stod(x));
    c.rows.push_back(row);
  }
  return c;
}

/// A free TCP port on 127.0.0.1 held open (listening) by the returned socket.
int hold_port(int* port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  listen(fd, 1);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  *port = ntohs(a.sin_port);
  return fd;
}

}  // namespace

TEST(FoxgloveLive, OfficialClientDecodesOdometryOfTheRunDespiteGarbage) {
  const std::string why = mppi_test::node_missing();
  if (!why.empty()) GTEST_SKIP() << "official client: " << why;
  const fs::path dir = fresh_dir("client");
  const fs::path out = dir / "out";
  const pid_t pid = start({pipeline(dir, "{port: 0}").string(), "-o", out.string()}, dir / "log");
  const std::string url = wait_for_url(dir / "log");
  ASSERT_FALSE(url.empty()) << slurp(dir / "log");
  const auto r = mppi_test::run_node("ws_check.mjs", quote(url) + " /odom 30 --garbage", (dir / "client.err").string());
  kill(pid, SIGINT);
  EXPECT_EQ(wait_for(pid), 130) << slurp(dir / "log");
  ASSERT_EQ(r.code, 0) << slurp(dir / "client.err");
  const json j = json::parse(r.out);
  EXPECT_EQ(j["serverInfo"]["name"], "mppi");
  EXPECT_NE(j["serverInfo"]["capabilities"].dump().find("\"time\""), std::string::npos);
  bool odom = false;
  for (const auto& c : j["channels"])
    if (c["topic"] == "/odom") {
      odom = true;
      EXPECT_EQ(c["schemaName"], "nav_msgs/msg/Odometry");
      EXPECT_EQ(c["encoding"], "cdr");
      EXPECT_EQ(c["schemaEncoding"], "ros2msg");
    }
  EXPECT_TRUE(odom);
  EXPECT_EQ(j["channels"].size(), 9u);  // the recording's channels (no command for a double integrator)
  // Garbage answered with status messages, the connection kept.
  std::string statuses = j["statuses"].dump();
  for (const char* s : {"not a JSON object", "unsupported op 'fly'", "unknown channel 4242", "unknown subscription 555",
                        "binary messages from clients"})
    EXPECT_NE(statuses.find(s), std::string::npos) << s << " in " << statuses;
  EXPECT_FALSE(j["times"].empty());
  // Odometry as the run had it: each message equals trajectory.csv's row of its time.
  const Csv traj = read_csv(out / "trajectory.csv");
  const int t = traj.col("t"), x = traj.col("true_x"), y = traj.col("true_y"), z = traj.col("true_z");
  ASSERT_EQ(j["messages"].size(), 30u);
  std::size_t row = 0;
  double last = -1;
  for (const auto& m : j["messages"]) {
    const double stamp = m["timestamp"].get<double>() * 1e-9;
    EXPECT_GT(stamp, last);
    last = stamp;
    while (row < traj.rows.size() && traj.rows[row][t] < stamp - 1e-6) ++row;
    ASSERT_LT(row, traj.rows.size()) << "no trajectory row at t=" << stamp;
    ASSERT_NEAR(traj.rows[row][t], stamp, 1e-6);
    const json& p = m["message"]["pose"]["pose"]["position"];
    EXPECT_NEAR(p["x"].get<double>(), traj.rows[row][x], 1e-6 * (1 + std::abs(traj.rows[row][x])));
    EXPECT_NEAR(p["y"].get<double>(), traj.rows[row][y], 1e-6 * (1 + std::abs(traj.rows[row][y])));
    EXPECT_NEAR(p["z"].get<double>(), traj.rows[row][z], 1e-6 * (1 + std::abs(traj.rows[row][z])));
    const json& h = m["message"]["header"]["stamp"];
    EXPECT_NEAR(h["sec"].get<double>() + h["nanosec"].get<double>() * 1e-9, stamp, 1e-9);
  }
  EXPECT_NE(slurp(dir / "log").find("foxglove: 1 client(s)"), std::string::npos) << slurp(dir / "log");
}

TEST(FoxgloveLive, PortInUseIsOneErrorAndTheRunGoesOn) {
  const fs::path dir = fresh_dir("port_in_use");
  int port = 0;
  const int fd = hold_port(&port);
  ASSERT_GT(port, 0);
  const fs::path out = dir / "out";
  const pid_t pid = start({pipeline(dir, "{port: " + std::to_string(port) + "}", 1.0).string(), "-o", out.string(),
                           "-q", "--duration", "1"},
                          dir / "log");
  EXPECT_EQ(wait_for(pid), 0);
  close(fd);
  const std::string log = slurp(dir / "log");
  const std::string expect = "foxglove: cannot listen on 127.0.0.1:" + std::to_string(port) + ": Address already in use";
  const auto at = log.find(expect);
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find(expect, at + 1), std::string::npos) << "once";
  EXPECT_NE(log.find("the run goes on without the live view"), std::string::npos);
  EXPECT_GT(read_csv(out / "timing.csv").rows.size(), 15u);
}

TEST(FoxgloveLive, AnAddressThatIsNotLoopbackNeedsTheOptIn) {
  const fs::path dir = fresh_dir("remote");
  const fs::path f = pipeline(dir, "{port: 0, address: 0.0.0.0}");
  const pid_t pid = start({f.string(), "--check"}, dir / "log");
  EXPECT_EQ(wait_for(pid), 2);
  const std::string log = slurp(dir / "log");
  EXPECT_NE(log.find(f.string() + ":13:"), std::string::npos) << log;
  EXPECT_NE(log.find("run.foxglove.address: '0.0.0.0' is not loopback"), std::string::npos) << log;
  EXPECT_NE(log.find("allow_remote: true"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  const fs::path g = pipeline(dir, "{port: 0, address: 0.0.0.0, allow_remote: true}");
  const pid_t ok = start({g.string(), "--check"}, dir / "log2");
  EXPECT_EQ(wait_for(ok), 0) << slurp(dir / "log2");
  const fs::path h = pipeline(dir, "{port: 0, address: localhost.example}");
  const pid_t bad = start({h.string(), "--check"}, dir / "log3");
  EXPECT_EQ(wait_for(bad), 2);
  EXPECT_NE(slurp(dir / "log3").find("is not an IPv4 or IPv6 address"), std::string::npos) << slurp(dir / "log3");
  const fs::path p = pipeline(dir, "{port: 70000}");
  const pid_t badport = start({p.string(), "--check"}, dir / "log4");
  EXPECT_EQ(wait_for(badport), 2);
  EXPECT_NE(slurp(dir / "log4").find("run.foxglove.port"), std::string::npos) << slurp(dir / "log4");
}

// ---------------------------------------------------------------- the server alone
namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

mppi::foxglove::Channel test_channel() {
  mppi::foxglove::Channel c;
  c.id = 1;
  c.topic = "/blob";
  c.encoding = "cdr";
  c.schema_name = "std_msgs/msg/Empty";
  c.schema = "";
  c.schema_encoding = "ros2msg";
  return c;
}

TEST(FoxgloveServer, PlainHttpRequestGetsA400AndTheServerGoesOn) {
  mppi::foxglove::Server s;
  mppi::foxglove::ServerOptions o;
  o.port = 0;
  std::string why;
  ASSERT_TRUE(s.start(o, {test_channel()}, &why)) << why;
  net::io_context ioc;
  tcp::socket sock(ioc);
  sock.connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(s.port())});
  const std::string req = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  net::write(sock, net::buffer(req));
  std::string reply;
  beast::error_code ec;
  char buf[512];
  for (;;) {
    const std::size_t n = sock.read_some(net::buffer(buf), ec);
    if (ec) break;
    reply.append(buf, n);
  }
  EXPECT_EQ(reply.rfind("HTTP/1.1 400", 0), 0u) << reply;
  EXPECT_NE(reply.find("foxglove.websocket.v1"), std::string::npos) << reply;
  // A proper client still connects afterwards.
  websocket::stream<tcp::socket> ws(ioc);
  ws.next_layer().connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(s.port())});
  ws.set_option(websocket::stream_base::decorator(
      [](websocket::request_type& r) { r.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1"); }));
  websocket::response_type res;
  ws.handshake(res, "127.0.0.1", "/");
  EXPECT_EQ(res[beast::http::field::sec_websocket_protocol], "foxglove.websocket.v1");
  beast::flat_buffer b;
  ws.read(b);
  EXPECT_NE(beast::buffers_to_string(b.data()).find("\"serverInfo\""), std::string::npos);
  EXPECT_EQ(s.stats().refused_requests, 1u);
  EXPECT_EQ(s.stats().clients, 1u);
  s.stop();
}

TEST(FoxgloveServer, ASlowClientLosesMessagesAndNeverBlocksThePublisher) {
  mppi::foxglove::Server s;
  mppi::foxglove::ServerOptions o;
  o.port = 0;
  o.max_queue_messages = 8;
  std::string why;
  ASSERT_TRUE(s.start(o, {test_channel()}, &why)) << why;
  net::io_context ioc;
  websocket::stream<tcp::socket> ws(ioc);
  ws.next_layer().open(tcp::v4());
  ws.next_layer().set_option(net::socket_base::receive_buffer_size(4096));  // a client that keeps little
  ws.next_layer().connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(s.port())});
  ws.set_option(websocket::stream_base::decorator(
      [](websocket::request_type& r) { r.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1"); }));
  ws.handshake("127.0.0.1", "/");
  beast::flat_buffer b;
  ws.read(b);  // serverInfo
  b.consume(b.size());
  ws.read(b);  // advertise
  b.consume(b.size());
  ws.write(net::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":1}]})")));
  for (int i = 0; i < 10000 && !s.wanted(1); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(s.wanted(1));
  // The client reads nothing: the socket buffers fill, then the queue (8 frames).
  const std::string payload(1 << 16, 'x');
  for (int i = 0; i < 2000; ++i) s.publish(1, static_cast<std::uint64_t>(i), payload);
  for (int i = 0; i < 1000 && s.stats().dropped == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto st = s.stats();
  EXPECT_GT(st.dropped, 1000u);
  EXPECT_LT(st.sent, 1000u);
  // What it does read is message data frames of its subscription, in order.
  ws.read(b);
  const std::string f = beast::buffers_to_string(b.data());
  ASSERT_GE(f.size(), 13u);
  EXPECT_EQ(f[0], 0x01);
  EXPECT_EQ(static_cast<unsigned char>(f[1]), 5);
  EXPECT_EQ(f.size(), 13u + payload.size());
  s.stop();
}
