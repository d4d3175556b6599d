#include "mppi/run_record/mcap_recorder.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "mppi/plugin.hpp"

namespace mppi::run_record {

McapRecorder::McapRecorder(std::string mode, std::string path) : mode_(std::move(mode)), path_(std::move(path)) {}

void McapRecorder::on_start(const RunInfo& info) {
  log_ = info.log;
  const bool want = mode_ == "mcap" || (mode_ == "auto" && info.clock == ClockMode::kSimulated);
  if (!want) return;
  if (path_.empty()) {
    if (info.output_dir.empty()) return;  // no output folder: nothing is written
    path_ = (std::filesystem::path(info.output_dir) / "run.mcap").string();
  }
  messages_.start(info);
  mcap::WriterOptions o;
  o.library = "mppi";
  std::string why;
  if (!writer_.open(path_, o, &why)) {
    if (log_) log_->error("recording off: " + why);
    return;
  }
  ids_.clear();
  for (const ChannelDef& c : messages_.channels()) {
    const std::uint16_t schema = writer_.add_schema(c.type, "ros2msg", c.schema);
    ids_.push_back(writer_.add_channel(schema, c.topic, "cdr", {{"offered_qos_profiles", c.qos_yaml()}}));
  }
  world_ = info.world;
  world_sent_ = false;
  failed_ = false;
  check();
}

void McapRecorder::sink(std::size_t channel, std::uint64_t ns, const std::string& cdr) {
  writer_.write(ids_[channel], ns, ns, reinterpret_cast<const std::uint8_t*>(cdr.data()), cdr.size());
}

void McapRecorder::check() {
  if (!writer_.failed() || failed_) return;
  failed_ = true;
  if (log_) log_->error(fmt::format("recording stopped: {} (the run goes on)", writer_.error()));
}

void McapRecorder::on_iteration(const RunObservation& obs) {
  if (!writer_.is_open() || writer_.failed()) return;
  const auto s = [this](std::size_t c, std::uint64_t ns, const std::string& b) { sink(c, ns, b); };
  messages_.iteration(obs, s);
  if (!world_sent_ && world_) {
    world_sent_ = true;
    messages_.map(*world_, 0.0, s);
  }
  check();
}

void McapRecorder::on_map(const VoxelGrid& map, double elapsed) {
  if (!writer_.is_open() || writer_.failed()) return;
  messages_.map(map, elapsed, [this](std::size_t c, std::uint64_t ns, const std::string& b) { sink(c, ns, b); });
  check();
}

void McapRecorder::on_finish(const std::string& stop_reason) {
  (void)stop_reason;
  if (!writer_.is_open()) return;
  const std::uint64_t n = writer_.message_count();
  const bool ok = writer_.close();
  check();
  if (ok && log_)
    log_->info(fmt::format("recording: {} ({} messages, {:.1f} MB)", path_, n, writer_.bytes_written() / 1e6));
}

}  // namespace mppi::run_record
