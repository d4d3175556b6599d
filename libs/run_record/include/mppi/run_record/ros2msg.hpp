// mppi/run_record/ros2msg.hpp - ROS 2 message definitions and their CDR encoding.
//
// ros2msg_schema() gives the schema text of the MCAP ros2 profile and of the
// Foxglove WebSocket protocol: the type's .msg text, then each dependency once
// after a line of 80 '=' and "MSG: pkg/Name". The .msg files are the official
// definitions shipped in idl/ros2msg/ (plus mppi_msgs/msg/Iteration).
//
// Cdr writes XCDR1 little-endian with the 4-byte encapsulation header
// (00 01 00 00), alignment counted from after it: the bytes a ROS 2 node
// publishes (the message encoding "cdr").
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>

namespace mppi::run_record {

/// Every shipped .msg text, keyed "pkg/msg/Name".
const std::map<std::string, std::string>& ros2msg_texts();
/// The schema text of `type` ("nav_msgs/msg/Odometry") with its dependencies;
/// "" + reason when a definition is missing.
std::string ros2msg_schema(const std::string& type, std::string* error);

class Cdr {
 public:
  Cdr() { buf_.assign("\x00\x01\x00\x00", 4); }
  void clear() { buf_.resize(4); }
  const std::string& bytes() const { return buf_; }

  void b(bool v) { u8(v ? 1 : 0); }
  void u8(std::uint8_t v) { buf_.push_back(static_cast<char>(v)); }
  void i32(std::int32_t v) { put(v); }
  void u32(std::uint32_t v) { put(v); }
  void u64(std::uint64_t v) { put(v); }
  void f32(float v) { put(v); }
  void f64(double v) { put(v); }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    buf_ += s;
    buf_.push_back('\0');
  }
  /// A sequence's length (its elements follow).
  void seq(std::size_t n) { u32(static_cast<std::uint32_t>(n)); }
  void bytes(const void* p, std::size_t n) {
    seq(n);
    buf_.append(static_cast<const char*>(p), n);
  }

 private:
  template <class T>
  void put(T v) {
    const std::size_t a = sizeof(T);
    while ((buf_.size() - 4) % a) buf_.push_back('\0');
    char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));  // little-endian host (x86-64, aarch64)
    buf_.append(raw, sizeof(T));
  }
  std::string buf_;
};

}  // namespace mppi::run_record
