// mppi/mcap/reader.hpp - reading an MCAP file record by record, for
// `mppi_mcap recover`: a file cut short (the process killed) is read up to
// its last complete, valid chunk and written again with a summary and footer.
// The input is untrusted: every length is checked against what is left, a
// chunk's size against the stated sizes (at most 256 MB uncompressed, and
// at most 4096 times its compressed size), its
// CRC when present; the first record that fails ends the reading
// (ReadResult says where and why). Fuzzed: tests/fuzz/fuzz_mcap_reader.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "mppi/mcap/writer.hpp"

namespace mppi::mcap {

struct ReadVisitor {
  std::function<void(const std::string& profile, const std::string& library)> header;
  std::function<void(std::uint16_t id, const std::string& name, const std::string& encoding, const std::string& data)>
      schema;
  std::function<void(std::uint16_t id, std::uint16_t schema_id, const std::string& topic,
                     const std::string& message_encoding, const Metadata& metadata)>
      channel;
  std::function<void(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, const std::uint8_t* data, std::size_t size)>
      message;
};

struct ReadResult {
  bool complete = false;       ///< reached DataEnd (the file was closed properly)
  std::uint64_t messages = 0;  ///< messages delivered
  std::uint64_t chunks = 0;    ///< chunks read whole
  std::uint64_t end = 0;       ///< offset where the reading stopped
  std::string stop;            ///< why it stopped before DataEnd ("" when complete)
};

/// Reads `bytes` (a whole file) in order; callbacks may be empty.
ReadResult read_records(const std::string& bytes, const ReadVisitor& visitor);

/// `in` -> `out`: every schema, channel and message readable from `in`, in a
/// complete, indexed file. False + one line when `in` cannot be read at all
/// (not MCAP) or `out` cannot be written; *result says what was kept.
bool recover(const std::string& in, const std::string& out, ReadResult* result, std::string* error);

}  // namespace mppi::mcap
