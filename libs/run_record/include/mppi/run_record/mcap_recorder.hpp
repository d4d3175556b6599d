// mppi/run_record/mcap_recorder.hpp - run.record: the run as <output>/run.mcap.
//
// A RunObserver (mppi/run_observer.hpp) that writes the channels of
// RunMessages into an MCAP file of the ROS 2 profile (message encoding "cdr",
// ros2msg schemas, rosbag2's offered_qos_profiles in each channel's metadata),
// zstd-compressed chunks of at most 1 s. Everything happens on the executive's
// writer thread; a write error (a full disk) stops the recording with one
// logged line and the run goes on.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/mcap/writer.hpp"
#include "mppi/run_observer.hpp"
#include "mppi/run_record/run_messages.hpp"

namespace mppi::run_record {

class McapRecorder : public RunObserver {
 public:
  /// `mode`: run.record ("auto": only with a simulated-clock transport,
  /// "mcap": always, "none": never). `path` "" = <output>/run.mcap.
  explicit McapRecorder(std::string mode, std::string path = "");
  void on_start(const RunInfo& info) override;
  void on_iteration(const RunObservation& obs) override;
  void on_map(const VoxelGrid& map, double elapsed) override;
  void on_finish(const std::string& stop_reason) override;

  bool recording() const { return writer_.is_open(); }
  const std::string& path() const { return path_; }

 private:
  void sink(std::size_t channel, std::uint64_t ns, const std::string& cdr);
  void check();
  std::string mode_, path_;
  Logger* log_ = nullptr;
  RunMessages messages_;
  mcap::Writer writer_;
  std::vector<std::uint16_t> ids_;
  const VoxelGrid* world_ = nullptr;
  bool world_sent_ = false;
  bool failed_ = false;
};

}  // namespace mppi::run_record
