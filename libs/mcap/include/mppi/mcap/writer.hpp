// mppi/mcap/writer.hpp - a small MCAP file writer (https://mcap.dev/spec).
//
// Layout written: magic, Header, then the data section (Schema and Channel
// records as they are added, Chunks each followed by their MessageIndex
// records), DataEnd with the data section's CRC, the summary section (Schema,
// Channel, Statistics, ChunkIndex groups), the summary offset section, Footer
// (with the summary CRC) and the closing magic.
//
// Chunks are compressed with zstd when the library was built with it
// (mppi::mcap::zstd_available()), carry the CRC of their uncompressed records,
// and are written whole and flushed: a file cut short (the process killed)
// holds every chunk written before, readable in order by a streaming reader
// and repairable with `mcap recover` (docs/observability.md).
//
// Not thread-safe: one thread writes. Write errors (a full disk) are kept:
// failed() is true, error() says why, and later writes are ignored.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace mppi::mcap {

enum class Compression { kNone, kZstd };
/// True when this build compresses with zstd.
bool zstd_available();

struct WriterOptions {
  std::string profile = "ros2";       ///< Header.profile
  std::string library = "mppi";       ///< Header.library
  Compression compression = Compression::kZstd;  ///< kNone when zstd is not available
  std::size_t chunk_bytes = 1 << 20;  ///< uncompressed bytes after which a chunk is written
  /// A chunk is also written once its messages span this long (log time) [ns].
  std::uint64_t chunk_span_ns = 1'000'000'000;
};

using Metadata = std::vector<std::pair<std::string, std::string>>;

class Writer {
 public:
  Writer() = default;
  ~Writer();  ///< closes (summary and footer) when still open
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Creates `path` and writes the magic and the Header. False + reason.
  bool open(const std::string& path, const WriterOptions& options, std::string* error);
  bool is_open() const { return file_ != nullptr; }

  /// Ids start at 1 (0 is "no schema"). Written at once into the data section.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const Metadata& metadata);
  /// A message on `channel` (log and publish time in ns); sequence numbers are
  /// counted per channel.
  void write(std::uint16_t channel, std::uint64_t log_time, std::uint64_t publish_time, const std::uint8_t* data,
             std::size_t size);
  /// Writes the open chunk now (if it holds anything) and flushes the file.
  void flush();
  /// The last chunk, DataEnd, summary, summary offsets, footer, magic. False
  /// when anything failed to be written (error()).
  bool close();

  bool failed() const { return failed_; }
  const std::string& error() const { return error_; }
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t bytes_written() const { return offset_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
    std::uint64_t index_length;
    std::string compression;
    std::uint64_t compressed_size, uncompressed_size;
  };
  void put(const std::string& bytes, bool data_section = true);
  void write_chunk();
  std::FILE* file_ = nullptr;
  WriterOptions options_;
  std::string path_;
  bool failed_ = false;
  std::string error_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;  // running CRC state of the bytes from the file's start
  std::vector<std::string> schemas_, channels_;  // records, repeated in the summary
  std::vector<std::uint32_t> sequence_;          // per channel (index = id - 1)
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  // The open chunk.
  std::string chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<ChunkIndex> chunks_;
};

/// CRC-32 (IEEE 802.3, as zlib's crc32): update `crc` (0 to start) with `n` bytes.
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t n);

}  // namespace mppi::mcap
