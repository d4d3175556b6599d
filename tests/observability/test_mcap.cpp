// MCAP files checked with the official reader (@mcap/core through
// tests/node/mcap_check.mjs: the indexed reader over the summary and chunk
// indexes, the streaming reader over every record with CRC checks, every
// message decoded against its ros2msg schema by @foxglove/rosmsg2-serialization):
// the writer on its own (chunks, indexes, statistics, a file cut short, a full
// disk), and mppi_run's recording against its trajectory.csv and timing.csv,
// stopped by SIGINT and killed by SIGKILL.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <mutex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/run_record/mcap_recorder.hpp"
#include "mppi/mcap/reader.hpp"
#include "mppi/mcap/writer.hpp"
#include "mppi/run_record/ros2msg.hpp"
#include "mppi/run_record/run_messages.hpp"
#include "observability/node_tools.hpp"

extern char** environ;
namespace fs = std::filesystem;
using nlohmann::json;
using mppi_test::quote;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "observability_out" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

#define REQUIRE_NODE()                                              \
  do {                                                              \
    const std::string why = mppi_test::node_missing();              \
    if (!why.empty()) GTEST_SKIP() << "official readers: " << why;  \
  } while (0)

/// mcap_check.mjs on `file`; the parsed JSON (fails the test on a reader error).
json check(const fs::path& file, const std::string& extra = "") {
  const std::string err = file.string() + ".reader.err";
  const auto r = mppi_test::run_node("mcap_check.mjs", quote(file.string()) + " " + extra, err);
  std::ifstream e(err);
  std::stringstream es;
  es << e.rdbuf();
  EXPECT_EQ(r.code, 0) << "the official reader refused " << file << ": " << es.str();
  if (r.code != 0 || r.out.empty()) return json::object();
  return json::parse(r.out);
}

const json* channel(const json& j, const std::string& topic) {
  for (const auto& c : j["channels"])
    if (c["topic"] == topic) return &c;
  return nullptr;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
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

// ---------------------------------------------------------------- mppi_run children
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
std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
/// Waits (at most 60 s) until `f` holds more than `bytes`; false if it never did.
bool wait_for_size(const fs::path& f, std::uintmax_t bytes) {
  for (int i = 0; i < 6000; ++i) {
    std::error_code ec;
    if (fs::exists(f, ec) && fs::file_size(f, ec) > bytes) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}
// The schemas and channels take about 25 kB; past 100 kB the file holds chunks.
constexpr std::uintmax_t kSomeChunks = 100'000;

/// The toy pipeline (3D double integrator in model_sim, lock-step) with a
/// rollout subsample; `goal_x` far away keeps it flying until stopped.
fs::path pipeline(const fs::path& dir, double goal_x, const std::string& record = "auto") {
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
    << "run: {plots: false, record: " << record << "}\n";
  const fs::path f = dir / "pipeline.yaml";
  std::ofstream(f) << s.str();
  return f;
}

}  // namespace

// ---------------------------------------------------------------- the writer alone
TEST(McapWriter, OfficialReaderReadsChunksIndexesAndStatistics) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("writer");
  const fs::path f = dir / "w.mcap";
  mppi::mcap::Writer w;
  mppi::mcap::WriterOptions o;
  o.chunk_bytes = 4096;  // many chunks
  std::string why;
  ASSERT_TRUE(w.open(f.string(), o, &why)) << why;
  const std::string schema = mppi::run_record::ros2msg_schema("rosgraph_msgs/msg/Clock", &why);
  ASSERT_FALSE(schema.empty()) << why;
  const auto s = w.add_schema("rosgraph_msgs/msg/Clock", "ros2msg", schema);
  const auto a = w.add_channel(s, "/clock", "cdr", {{"offered_qos_profiles", ""}});
  const auto b = w.add_channel(s, "/clock2", "cdr", {});
  for (int i = 0; i < 1000; ++i) {
    mppi::run_record::Cdr c;
    c.i32(i / 10);
    c.u32(static_cast<std::uint32_t>(i % 10) * 100'000'000u);
    const std::uint64_t t = static_cast<std::uint64_t>(i) * 100'000'000ull;
    const auto* p = reinterpret_cast<const std::uint8_t*>(c.bytes().data());
    w.write(a, t, t, p, c.bytes().size());
    if (i % 3 == 0) w.write(b, t + 1, t, p, c.bytes().size());
  }
  ASSERT_TRUE(w.close()) << w.error();
  const json j = check(f, "--dump /clock");
  ASSERT_FALSE(j.empty());
  EXPECT_EQ(j["profile"], "ros2");
  EXPECT_EQ(j["stream"]["messages"], 1334);
  EXPECT_TRUE(j["stream"]["footer"].get<bool>());
  EXPECT_GT(j["chunks"].get<int>(), 5);
  EXPECT_EQ(j["stream"]["chunks"], j["chunks"]);
  EXPECT_EQ(j["statistics"]["messageCount"], 1334);
  EXPECT_EQ(j["statistics"]["channelCount"], 2);
  EXPECT_EQ(j["statistics"]["messageStartTime"], 0);
  EXPECT_EQ(j["statistics"]["messageEndTime"], 99'900'000'001ull);
  const json* ca = channel(j, "/clock");
  const json* cb = channel(j, "/clock2");
  ASSERT_TRUE(ca && cb);
  EXPECT_EQ((*ca)["count"], 1000);
  EXPECT_EQ((*cb)["count"], 334);
  EXPECT_EQ((*ca)["schema"], "rosgraph_msgs/msg/Clock");
  EXPECT_EQ((*cb)["log_times"][1], 300'000'001ull);
  const json& d = j["dump"]["/clock"];
  ASSERT_EQ(d.size(), 1000u);
  EXPECT_EQ(d[123]["message"]["clock"]["sec"], 12);
  EXPECT_EQ(d[123]["message"]["clock"]["nanosec"], 300'000'000);
  EXPECT_EQ(d[123]["sequence"], 123);
}

TEST(McapWriter, FileCutShortKeepsEveryCompleteChunk) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("cut");
  const fs::path f = dir / "w.mcap";
  mppi::mcap::Writer w;
  std::string why;
  ASSERT_TRUE(w.open(f.string(), {}, &why)) << why;
  const auto ch = w.add_channel(0, "/raw", "", {});
  std::uint64_t cut = 0;
  const std::uint8_t data[16] = {1, 2, 3};
  for (int i = 0; i < 50; ++i) {
    w.write(ch, i, i, data, sizeof data);
    if (i % 10 == 9) {
      w.flush();                               // a chunk of 10 messages
      if (i == 29) cut = w.bytes_written() + 40;  // 3 chunks, then part of the 4th
    }
  }
  ASSERT_TRUE(w.close());
  const std::string all = slurp(f);
  std::ofstream(dir / "cut.mcap", std::ios::binary) << all.substr(0, cut);
  const json j = check(dir / "cut.mcap", "--stream-only");
  EXPECT_EQ(j["stream"]["messages"], 30);
  EXPECT_EQ(j["stream"]["chunks"], 3);
  EXPECT_FALSE(j["stream"]["footer"].get<bool>());
}

TEST(McapWriter, FullDiskIsOneErrorAndLaterWritesAreIgnored) {
  mppi::mcap::Writer w;
  std::string why;
  ASSERT_TRUE(w.open("/dev/full", {}, &why)) << why;  // buffered: the header fits the stdio buffer
  const auto ch = w.add_channel(0, "/raw", "", {});
  std::vector<std::uint8_t> big(1 << 16, 7);
  for (int i = 0; i < 100 && !w.failed(); ++i) w.write(ch, i, i, big.data(), big.size());
  EXPECT_TRUE(w.failed());
  EXPECT_NE(w.error().find("/dev/full"), std::string::npos) << w.error();
  EXPECT_NE(w.error().find("No space left"), std::string::npos) << w.error();
  EXPECT_FALSE(w.close());
  EXPECT_EQ(w.error().find('\n'), std::string::npos);
}

TEST(Ros2Msg, SchemaCarriesEachDependencyOnce) {
  std::string why;
  const std::string s = mppi::run_record::ros2msg_schema("nav_msgs/msg/Odometry", &why);
  ASSERT_FALSE(s.empty()) << why;
  for (const char* dep : {"MSG: std_msgs/Header", "MSG: builtin_interfaces/Time", "MSG: geometry_msgs/PoseWithCovariance",
                          "MSG: geometry_msgs/Pose", "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Quaternion",
                          "MSG: geometry_msgs/TwistWithCovariance", "MSG: geometry_msgs/Twist",
                          "MSG: geometry_msgs/Vector3"}) {
    const auto at = s.find(std::string(dep) + "\n");
    EXPECT_NE(at, std::string::npos) << dep;
    EXPECT_EQ(s.find(std::string(dep) + "\n", at + 1), std::string::npos) << dep << " twice";
  }
  EXPECT_TRUE(mppi::run_record::ros2msg_schema("nav_msgs/msg/Nope", &why).empty());
  EXPECT_NE(why.find("nav_msgs/msg/Nope"), std::string::npos);
}

// ---------------------------------------------------------------- mppi_run's recording
TEST(McapRecording, EveryChannelMatchesTrajectoryAndTiming) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("run");
  const fs::path out = dir / "out";
  const pid_t pid = start({pipeline(dir, 3.0).string(), "-o", out.string(), "-q"}, dir / "mppi_run.log");
  ASSERT_EQ(wait_for(pid), 0) << slurp(dir / "mppi_run.log");
  const Csv traj = read_csv(out / "trajectory.csv");
  const Csv timing = read_csv(out / "timing.csv");
  ASSERT_GT(traj.rows.size(), 20u);
  ASSERT_EQ(traj.rows.size(), timing.rows.size());
  const json j = check(out / "run.mcap", "--dump /odom --dump /mppi/iteration --dump /mppi/optimal_path");
  ASSERT_FALSE(j.empty());
  EXPECT_EQ(j["profile"], "ros2");
  const std::size_t n = traj.rows.size();
  const std::vector<std::pair<std::string, std::string>> per_iteration = {
      {"/odom", "nav_msgs/msg/Odometry"},
      {"/tf", "tf2_msgs/msg/TFMessage"},
      {"/clock", "rosgraph_msgs/msg/Clock"},
      {"/mppi/optimal_path", "nav_msgs/msg/Path"},
      {"/mppi/rollouts", "visualization_msgs/msg/MarkerArray"},
      {"/mppi/iteration", "mppi_msgs/msg/Iteration"}};
  const int tcol = traj.col("t");
  for (const auto& [topic, type] : per_iteration) {
    const json* c = channel(j, topic);
    ASSERT_TRUE(c) << topic;
    EXPECT_EQ((*c)["schema"], type) << topic;
    EXPECT_EQ((*c)["schema_encoding"], "ros2msg");
    EXPECT_EQ((*c)["message_encoding"], "cdr");
    EXPECT_NE((*c)["metadata"]["offered_qos_profiles"].get<std::string>().find("reliability: 1"), std::string::npos);
    ASSERT_EQ((*c)["count"].get<std::size_t>(), n) << topic;
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_NEAR((*c)["log_times"][i].get<double>() * 1e-9, traj.rows[i][tcol], 1e-6) << topic << " message " << i;
  }
  const json* goal = channel(j, "/goal_pose");
  ASSERT_TRUE(goal);
  EXPECT_EQ((*goal)["count"], 1);
  const json* diag = channel(j, "/diagnostics");
  ASSERT_TRUE(diag);
  EXPECT_EQ((*diag)["schema"], "diagnostic_msgs/msg/DiagnosticArray");
  EXPECT_EQ((*diag)["count"].get<int>(), static_cast<int>(std::floor(traj.rows.back()[tcol])) + 1);
  // Odometry is the simulator's true state (model_sim: no estimator) and the
  // iteration record is timing.csv's row.
  const json& odom = j["dump"]["/odom"];
  const json& iter = j["dump"]["/mppi/iteration"];
  ASSERT_EQ(odom.size(), n);
  ASSERT_EQ(iter.size(), n);
  const int x = traj.col("true_x"), y = traj.col("true_y"), z = traj.col("true_z"), vx = traj.col("true_vx");
  const int ess = timing.col("ess"), total = timing.col("total_ms"), it = timing.col("iteration");
  for (std::size_t i = 0; i < n; ++i) {
    const json& p = odom[i]["message"]["pose"]["pose"]["position"];
    EXPECT_NEAR(p["x"].get<double>(), traj.rows[i][x], 1e-6) << i;
    EXPECT_NEAR(p["y"].get<double>(), traj.rows[i][y], 1e-6) << i;
    EXPECT_NEAR(p["z"].get<double>(), traj.rows[i][z], 1e-6) << i;
    EXPECT_NEAR(odom[i]["message"]["twist"]["twist"]["linear"]["x"].get<double>(), traj.rows[i][vx], 1e-6) << i;
    EXPECT_EQ(odom[i]["message"]["header"]["frame_id"], "world");
    EXPECT_EQ(iter[i]["message"]["iteration"].get<double>(), timing.rows[i][it]);
    EXPECT_NEAR(iter[i]["message"]["ess"].get<double>(), timing.rows[i][ess], 1e-3 + 1e-3 * timing.rows[i][ess]);
    EXPECT_NEAR(iter[i]["message"]["iteration_ms"].get<double>(), timing.rows[i][total], 1e-4);
    EXPECT_EQ(iter[i]["message"]["lambda"].get<double>(), 1.0);
  }
  // The optimal path holds horizon + 1 poses, the first at the state.
  const json& path = j["dump"]["/mppi/optimal_path"];
  ASSERT_EQ(path.size(), n);
  EXPECT_EQ(path[3]["message"]["poses"].size(), 21u);
  EXPECT_NEAR(path[3]["message"]["poses"][0]["pose"]["position"]["x"].get<double>(), traj.rows[3][x], 1e-5);
  const json summary = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["observer_records_dropped"], 0);
}

TEST(McapRecording, RecordNoneWritesNoFileAndBadValueIsOneLine) {
  const fs::path dir = fresh_dir("none");
  const fs::path out = dir / "out";
  const pid_t pid =
      start({pipeline(dir, 1.0, "none").string(), "-o", out.string(), "-q", "--duration", "1"}, dir / "log");
  ASSERT_EQ(wait_for(pid), 0) << slurp(dir / "log");
  EXPECT_TRUE(fs::exists(out / "timing.csv"));
  EXPECT_FALSE(fs::exists(out / "run.mcap"));
  const fs::path bad = pipeline(dir, 1.0, "bag");
  const pid_t pid2 = start({bad.string(), "--check"}, dir / "bad.log");
  EXPECT_EQ(wait_for(pid2), 2);
  const std::string msg = slurp(dir / "bad.log");
  EXPECT_NE(msg.find(bad.string() + ":10:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("record"), std::string::npos) << msg;
  EXPECT_NE(msg.find("mcap"), std::string::npos) << msg;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;
}

TEST(McapRecording, SigintLeavesAFileWithItsSummary) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("sigint");
  const fs::path out = dir / "out";
  const pid_t pid = start({pipeline(dir, 1e4).string(), "-o", out.string(), "-q"}, dir / "log");
  ASSERT_TRUE(wait_for_size(out / "run.mcap", kSomeChunks)) << slurp(dir / "log");
  kill(pid, SIGINT);
  EXPECT_EQ(wait_for(pid), 130) << slurp(dir / "log");
  const json j = check(out / "run.mcap");  // the indexed reader needs the summary and footer
  ASSERT_FALSE(j.empty());
  const std::size_t rows = read_csv(out / "timing.csv").rows.size();
  const json* odom = channel(j, "/odom");
  ASSERT_TRUE(odom);
  EXPECT_EQ((*odom)["count"].get<std::size_t>(), rows);
  EXPECT_EQ(j["stream"]["messages"], j["statistics"]["messageCount"]);
}

TEST(McapRecording, SigkillLeavesEveryChunkWrittenBefore) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("sigkill");
  const fs::path out = dir / "out";
  const pid_t pid = start({pipeline(dir, 1e4).string(), "-o", out.string(), "-q"}, dir / "log");
  ASSERT_TRUE(wait_for_size(out / "run.mcap", kSomeChunks)) << slurp(dir / "log");
  kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
  const json j = check(out / "run.mcap", "--stream-only");
  ASSERT_FALSE(j.empty());
  EXPECT_GT(j["stream"]["chunks"].get<int>(), 0);
  EXPECT_GT(j["stream"]["messages"].get<int>(), 20);
  EXPECT_FALSE(j["stream"]["footer"].get<bool>());
  // mppi_mcap recover: the same messages in a complete, indexed file.
  const fs::path fixed = dir / "fixed.mcap";
  const std::string cmd = std::string(MPPI_MCAP_EXE) + " recover '" + (out / "run.mcap").string() + "' '" +
                          fixed.string() + "' > '" + (dir / "recover.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "recover.log");
  EXPECT_NE(slurp(dir / "recover.log").find("complete chunks"), std::string::npos) << slurp(dir / "recover.log");
  const json k = check(fixed);
  ASSERT_FALSE(k.empty());
  EXPECT_EQ(k["statistics"]["messageCount"], j["stream"]["messages"]);
  EXPECT_EQ(k["stream"]["messages"], j["stream"]["messages"]);
  EXPECT_EQ(k["channels"].size(), j["channels"].size());
  const json* odom = channel(k, "/odom");
  ASSERT_TRUE(odom);
  EXPECT_EQ((*odom)["schema"], "nav_msgs/msg/Odometry");
  EXPECT_GT((*odom)["count"].get<int>(), 5);
}

TEST(McapRecover, ACompleteFileIsCopiedAndOtherFilesAreRefused) {
  REQUIRE_NODE();
  const fs::path dir = fresh_dir("recover");
  const fs::path f = dir / "w.mcap";
  std::uint64_t third_chunk = 0;
  {
    mppi::mcap::Writer w;
    std::string why;
    ASSERT_TRUE(w.open(f.string(), {}, &why)) << why;
    const auto ch = w.add_channel(0, "/raw", "", {{"k", "v"}});
    const std::uint8_t data[4] = {9, 8, 7, 6};
    for (int i = 0; i < 100; ++i) {
      w.write(ch, i, i, data, sizeof data);
      if (i % 25 == 24) w.flush();
      if (i == 49) third_chunk = w.bytes_written();  // two chunks and their indexes written
    }
    ASSERT_TRUE(w.close());
  }
  const auto run = [&](const fs::path& in, const fs::path& out) {
    const std::string cmd = std::string(MPPI_MCAP_EXE) + " recover '" + in.string() + "' '" + out.string() + "' > '" +
                            (dir / "log").string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  ASSERT_EQ(run(f, dir / "copy.mcap"), 0) << slurp(dir / "log");
  EXPECT_NE(slurp(dir / "log").find("complete; "), std::string::npos) << slurp(dir / "log");
  EXPECT_NE(slurp(dir / "log").find("100 messages, 4 chunks"), std::string::npos) << slurp(dir / "log");
  const json j = check(dir / "copy.mcap");
  EXPECT_EQ(j["statistics"]["messageCount"], 100);
  ASSERT_EQ(j["channels"].size(), 1u);
  EXPECT_EQ(j["channels"][0]["metadata"]["k"], "v");
  // A chunk with a wrong CRC ends the reading there: the chunks before it are kept.
  std::string bytes = slurp(f);
  ASSERT_EQ(bytes[third_chunk], '\x06');  // the third chunk's opcode
  bytes[third_chunk + 60] ^= 0x5A;         // inside its compressed records
  std::ofstream(dir / "bad_crc.mcap", std::ios::binary) << bytes;
  ASSERT_EQ(run(dir / "bad_crc.mcap", dir / "kept.mcap"), 0) << slurp(dir / "log");
  EXPECT_NE(slurp(dir / "log").find("is malformed"), std::string::npos) << slurp(dir / "log");
  EXPECT_EQ(check(dir / "kept.mcap")["statistics"]["messageCount"], 50);
  std::ofstream(dir / "text.mcap") << "hello, not an MCAP file\n";
  EXPECT_EQ(run(dir / "text.mcap", dir / "out.mcap"), 1);
  const std::string log = slurp(dir / "log");
  EXPECT_NE(log.find("not an MCAP file"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  EXPECT_EQ(run(dir / "missing.mcap", dir / "out.mcap"), 1);
  EXPECT_NE(slurp(dir / "log").find("cannot read"), std::string::npos);
}

// ---------------------------------------------------------------- the Foxglove layout
TEST(FoxgloveLayout, EveryTopicAndPlottedFieldIsOneTheRunHas) {
  std::ifstream in(std::string(MPPI_TEST_SOURCE_DIR) + "/config/foxglove_layout.json");
  ASSERT_TRUE(in);
  const json layout = json::parse(in);
  mppi::run_record::RunMessages m;
  mppi::RunInfo info;
  info.clock = mppi::ClockMode::kSimulated;
  info.rollouts = 1;
  m.start(info);
  auto has_topic = [&](const std::string& t) {
    for (const auto& c : m.channels())
      if (c.topic == t) return true;
    return false;
  };
  const std::string iteration = mppi::run_record::ros2msg_texts().at("mppi_msgs/msg/Iteration");
  int topics = 0, plots = 0;
  for (const auto& [id, panel] : layout["configById"].items()) {
    if (panel.contains("topics"))
      for (const auto& [topic, cfg] : panel["topics"].items()) {
        EXPECT_TRUE(has_topic(topic)) << id << ": " << topic;
        ++topics;
      }
    if (panel.contains("paths"))
      for (const auto& p : panel["paths"]) {
        const std::string v = p["value"];
        const auto dot = v.find('.');
        ASSERT_NE(dot, std::string::npos) << v;
        EXPECT_TRUE(has_topic(v.substr(0, dot))) << v;
        EXPECT_EQ(v.substr(0, dot), "/mppi/iteration");
        const std::string field = " " + v.substr(dot + 1);
        EXPECT_TRUE(iteration.find(field + " ") != std::string::npos || iteration.find(field + "\n") != std::string::npos)
            << "no field in Iteration.msg: " << v;
        ++plots;
      }
    if (panel.contains("topicToRender")) EXPECT_TRUE(has_topic(panel["topicToRender"])) << id;
  }
  EXPECT_EQ(topics, 5);
  EXPECT_EQ(plots, 6);
}

// ---------------------------------------------------------------- a full disk while recording
namespace {
struct CaptureLog : mppi::Logger {
  void log(Level, const std::string& m) override {
    std::lock_guard<std::mutex> lk(mu);
    lines.push_back(m);
  }
  std::mutex mu;
  std::vector<std::string> lines;
};
}  // namespace

TEST(McapRecording, AFullDiskStopsTheRecordingWithOneLineAndTheRunGoesOn) {
  const fs::path dir = fresh_dir("full_disk");
  const fs::path f = pipeline(dir, 1e4);
  mppi::PipelineConfig cfg = mppi::load_pipeline(f.string());
  mppi::ExecutiveOptions eo;
  eo.output_dir = (dir / "out").string();
  eo.quiet = true;
  eo.handle_signals = false;
  eo.duration = 5.0;
  CaptureLog log;
  eo.logger = &log;
  eo.observers.push_back(std::make_shared<mppi::run_record::McapRecorder>("mcap", "/dev/full"));
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "duration");
  int stopped = 0;
  std::string all;
  for (const auto& l : log.lines) {
    all += l + "\n";
    if (l.rfind("recording stopped: write to '/dev/full' failed: No space left on device (the run goes on)", 0) == 0)
      ++stopped;
  }
  EXPECT_EQ(stopped, 1) << all;
  EXPECT_EQ(read_csv(dir / "out" / "timing.csv").rows.size(), r.iterations);
  EXPECT_GE(r.iterations, 100u);  // 5 s at 20 Hz
}
