// mppi/run_record/foxglove_live.hpp - run.foxglove: the live view of a run.
//
// A RunObserver that serves the channels of RunMessages (the same as the
// recording) with the Foxglove WebSocket server (mppi/foxglove/server.hpp):
// the goal and the map are latched (a client that subscribes late gets the
// last one), a simulated clock is sent as time frames. Messages are encoded
// only while some client subscribes to their channel. A port in use or any
// other start failure is one logged error: the run goes on without it.
#pragma once

#include <string>

#include "mppi/config.hpp"
#include "mppi/foxglove/server.hpp"
#include "mppi/run_observer.hpp"
#include "mppi/run_record/run_messages.hpp"

namespace mppi::run_record {

class FoxgloveLive : public RunObserver {
 public:
  explicit FoxgloveLive(const FoxgloveSettings& settings) : settings_(settings) {}
  void on_start(const RunInfo& info) override;
  void on_iteration(const RunObservation& obs) override;
  void on_map(const VoxelGrid& map, double elapsed) override;
  void on_finish(const std::string& stop_reason) override;
  int port() const { return server_.port(); }

 private:
  void sink(std::size_t channel, std::uint64_t ns, const std::string& cdr);
  FoxgloveSettings settings_;
  Logger* log_ = nullptr;
  RunMessages messages_;
  foxglove::Server server_;
  bool running_ = false;
  const VoxelGrid* world_ = nullptr;
  bool world_sent_ = false;
};

}  // namespace mppi::run_record
