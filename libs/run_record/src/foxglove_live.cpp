#include "mppi/run_record/foxglove_live.hpp"

#include <fmt/format.h>

#include "mppi/plugin.hpp"

namespace mppi::run_record {

void FoxgloveLive::on_start(const RunInfo& info) {
  log_ = info.log;
  if (!settings_.enabled) return;
  messages_.start(info);
  std::vector<foxglove::Channel> channels;
  for (std::size_t i = 0; i < messages_.channels().size(); ++i) {
    const ChannelDef& d = messages_.channels()[i];
    foxglove::Channel c;
    c.id = static_cast<std::uint32_t>(i + 1);
    c.topic = d.topic;
    c.encoding = "cdr";
    c.schema_name = d.type;
    c.schema = d.schema;
    c.schema_encoding = "ros2msg";
    c.latched = d.latched;
    channels.push_back(std::move(c));
  }
  foxglove::ServerOptions o;
  o.address = settings_.address;
  o.port = settings_.port;
  o.time = messages_.simulated();
  std::string why;
  running_ = server_.start(o, std::move(channels), &why);
  if (!running_) {
    if (log_) log_->error(why + "; the run goes on without the live view");
    return;
  }
  const bool v6 = settings_.address.find(':') != std::string::npos;
  if (log_)
    log_->info(fmt::format("foxglove: live view on ws://{}{}{}:{} (Foxglove: Open connection, Foxglove WebSocket)",
                           v6 ? "[" : "", settings_.address, v6 ? "]" : "", server_.port()));
  world_ = info.world;
  world_sent_ = false;
}

void FoxgloveLive::sink(std::size_t channel, std::uint64_t ns, const std::string& cdr) {
  server_.publish(static_cast<std::uint32_t>(channel + 1), ns, cdr);
}

void FoxgloveLive::on_iteration(const RunObservation& obs) {
  if (!running_) return;
  const auto s = [this](std::size_t c, std::uint64_t ns, const std::string& b) { sink(c, ns, b); };
  messages_.iteration(obs, s);
  if (messages_.simulated()) server_.time(to_ns(obs.time));
  if (!world_sent_ && world_) {
    world_sent_ = true;
    messages_.map(*world_, 0.0, s);
  }
}

void FoxgloveLive::on_map(const VoxelGrid& map, double elapsed) {
  if (!running_) return;
  messages_.map(map, elapsed, [this](std::size_t c, std::uint64_t ns, const std::string& b) { sink(c, ns, b); });
}

void FoxgloveLive::on_finish(const std::string& stop_reason) {
  (void)stop_reason;
  if (!running_) return;
  const foxglove::ServerStats st = server_.stats();
  server_.stop();
  running_ = false;
  if (log_)
    log_->info(fmt::format("foxglove: {} client(s), {} messages sent, {} dropped (slow clients), {} refused connections",
                           st.clients, st.sent, st.dropped, st.refused_requests));
}

}  // namespace mppi::run_record
