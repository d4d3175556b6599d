#include "mppi/mcap/writer.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#ifdef MPPI_MCAP_ZSTD
#include <zstd.h>
#endif

namespace mppi::mcap {

namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr std::size_t kMagicSize = 8;

enum Op : std::uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kStatistics = 0x0B, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};

// Little-endian serialisation of the spec's field types.
void u8(std::string& b, std::uint8_t v) { b.push_back(static_cast<char>(v)); }
void u16(std::string& b, std::uint16_t v) { for (int i = 0; i < 2; ++i) b.push_back(static_cast<char>(v >> (8 * i))); }
void u32(std::string& b, std::uint32_t v) { for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>(v >> (8 * i))); }
void u64(std::string& b, std::uint64_t v) { for (int i = 0; i < 8; ++i) b.push_back(static_cast<char>(v >> (8 * i))); }
void str(std::string& b, const std::string& s) {
  u32(b, static_cast<std::uint32_t>(s.size()));
  b += s;
}
/// One record: opcode, content length, content.
std::string record(std::uint8_t op, const std::string& content) {
  std::string r;
  r.reserve(9 + content.size());
  u8(r, op);
  u64(r, content.size());
  r += content;
  return r;
}

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  const auto* p = static_cast<const std::uint8_t*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

bool zstd_available() {
#ifdef MPPI_MCAP_ZSTD
  return true;
#else
  return false;
#endif
}

Writer::~Writer() {
  if (file_) close();
}

bool Writer::open(const std::string& path, const WriterOptions& options, std::string* error) {
  if (file_) close();
  options_ = options;
  if (!zstd_available()) options_.compression = Compression::kNone;
  path_ = path;
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) {
    if (error) *error = "cannot create '" + path + "': " + std::strerror(errno);
    return false;
  }
  failed_ = false;
  error_.clear();
  offset_ = 0;
  data_crc_ = 0;
  schemas_.clear();
  channels_.clear();
  sequence_.clear();
  channel_counts_.clear();
  chunks_.clear();
  chunk_.clear();
  chunk_index_.clear();
  message_count_ = first_time_ = last_time_ = 0;
  put(std::string(kMagic, kMagicSize));
  std::string h;
  str(h, options_.profile);
  str(h, options_.library);
  put(record(kHeader, h));
  std::fflush(file_);
  if (failed_ && error) *error = error_;
  return !failed_;
}

void Writer::put(const std::string& bytes, bool data_section) {
  if (!file_ || failed_) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    failed_ = true;
    error_ = "write to '" + path_ + "' failed: " + std::strerror(errno);
    return;
  }
  if (data_section) data_crc_ = crc32_update(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  std::string c;
  u16(c, id);
  str(c, name);
  str(c, encoding);
  str(c, data);  // bytes with a uint32 length, like a string
  schemas_.push_back(record(kSchema, c));
  put(schemas_.back());
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding, const Metadata& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  std::string c;
  u16(c, id);
  u16(c, schema_id);
  str(c, topic);
  str(c, message_encoding);
  std::string m;
  for (const auto& kv : metadata) {
    str(m, kv.first);
    str(m, kv.second);
  }
  str(c, m);  // map<string, string>: byte length, then the pairs
  channels_.push_back(record(kChannel, c));
  sequence_.push_back(0);
  put(channels_.back());
  return id;
}

void Writer::write(std::uint16_t channel, std::uint64_t log_time, std::uint64_t publish_time,
                   const std::uint8_t* data, std::size_t size) {
  if (!file_ || failed_ || channel == 0 || channel > sequence_.size()) return;
  if (chunk_.empty()) {
    chunk_start_ = chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel].emplace_back(log_time, chunk_.size());
  std::string c;
  c.reserve(22 + size);
  u16(c, channel);
  u32(c, sequence_[channel - 1]++);
  u64(c, log_time);
  u64(c, publish_time);
  c.append(reinterpret_cast<const char*>(data), size);
  chunk_ += record(kMessage, c);
  if (message_count_ == 0) first_time_ = last_time_ = log_time;
  first_time_ = std::min(first_time_, log_time);
  last_time_ = std::max(last_time_, log_time);
  ++message_count_;
  ++channel_counts_[channel];
  if (chunk_.size() >= options_.chunk_bytes || chunk_end_ - chunk_start_ >= options_.chunk_span_ns) write_chunk();
}

void Writer::flush() {
  write_chunk();
  if (file_ && !failed_ && std::fflush(file_) != 0) {
    failed_ = true;
    error_ = "write to '" + path_ + "' failed: " + std::strerror(errno);
  }
}

void Writer::write_chunk() {
  if (chunk_.empty() || !file_ || failed_) {
    chunk_.clear();
    chunk_index_.clear();
    return;
  }
  std::string compression;
  std::string payload;
#ifdef MPPI_MCAP_ZSTD
  if (options_.compression == Compression::kZstd) {
    payload.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(payload.data(), payload.size(), chunk_.data(), chunk_.size(), 3);
    if (!ZSTD_isError(n)) {
      payload.resize(n);
      compression = "zstd";
    } else {
      payload.clear();
    }
  }
#endif
  if (compression.empty()) payload = chunk_;
  ChunkIndex ci;
  ci.start_time = chunk_start_;
  ci.end_time = chunk_end_;
  ci.offset = offset_;
  ci.compression = compression;
  ci.compressed_size = payload.size();
  ci.uncompressed_size = chunk_.size();
  std::string c;
  c.reserve(40 + compression.size() + payload.size());
  u64(c, chunk_start_);
  u64(c, chunk_end_);
  u64(c, chunk_.size());
  u32(c, crc32_update(0, chunk_.data(), chunk_.size()));
  str(c, compression);
  u64(c, payload.size());
  c += payload;
  const std::string rec = record(kChunk, c);
  ci.length = rec.size();
  put(rec);
  const std::uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m;
    u16(m, channel);
    u32(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& e : entries) {
      u64(m, e.first);
      u64(m, e.second);
    }
    ci.index_offsets.emplace_back(channel, offset_);
    put(record(kMessageIndex, m));
  }
  ci.index_length = offset_ - index_start;
  chunks_.push_back(std::move(ci));
  chunk_.clear();
  chunk_index_.clear();
  // Whole chunks reach the disk one by one: a file cut short keeps them.
  if (!failed_ && std::fflush(file_) != 0) {
    failed_ = true;
    error_ = "write to '" + path_ + "' failed: " + std::strerror(errno);
  }
}

bool Writer::close() {
  if (!file_) return !failed_;
  write_chunk();
  {
    std::string d;
    u32(d, data_crc_);
    put(record(kDataEnd, d), false);
  }
  // Summary section: groups of Schema, Channel, Statistics, ChunkIndex records.
  const std::uint64_t summary_start = offset_;
  std::uint32_t summary_crc = 0;
  std::string summary;
  struct Group { std::uint8_t op; std::uint64_t start, length; };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const auto& r : records) summary += r;
    groups.push_back({op, start, summary_start + summary.size() - start});
  };
  group(kSchema, schemas_);
  group(kChannel, channels_);
  {
    std::string s;
    u64(s, message_count_);
    u16(s, static_cast<std::uint16_t>(schemas_.size()));
    u32(s, static_cast<std::uint32_t>(channels_.size()));
    u32(s, 0);  // attachments
    u32(s, 0);  // metadata
    u32(s, static_cast<std::uint32_t>(chunks_.size()));
    u64(s, first_time_);
    u64(s, last_time_);
    std::string counts;
    for (const auto& [channel, n] : channel_counts_) {
      u16(counts, channel);
      u64(counts, n);
    }
    str(s, counts);
    group(kStatistics, {record(kStatistics, s)});
  }
  std::vector<std::string> indexes;
  for (const auto& ci : chunks_) {
    std::string s;
    u64(s, ci.start_time);
    u64(s, ci.end_time);
    u64(s, ci.offset);
    u64(s, ci.length);
    std::string offsets;
    for (const auto& o : ci.index_offsets) {
      u16(offsets, o.first);
      u64(offsets, o.second);
    }
    str(s, offsets);
    u64(s, ci.index_length);
    str(s, ci.compression);
    u64(s, ci.compressed_size);
    u64(s, ci.uncompressed_size);
    indexes.push_back(record(kChunkIndex, s));
  }
  group(kChunkIndex, indexes);
  const std::uint64_t offsets_start = summary_start + summary.size();
  for (const auto& g : groups) {
    std::string s;
    u8(s, g.op);
    u64(s, g.start);
    u64(s, g.length);
    summary += record(kSummaryOffset, s);
  }
  // Footer: the summary CRC covers the summary and summary offset sections
  // and the footer up to (not including) the CRC field itself.
  std::string footer;
  u8(footer, kFooter);
  u64(footer, 20);
  u64(footer, summary_start);
  u64(footer, offsets_start);
  summary_crc = crc32_update(crc32_update(0, summary.data(), summary.size()), footer.data(), footer.size());
  u32(footer, summary_crc);
  put(summary, false);
  put(footer, false);
  put(std::string(kMagic, kMagicSize), false);
  if (std::fclose(file_) != 0 && !failed_) {
    failed_ = true;
    error_ = "closing '" + path_ + "' failed: " + std::strerror(errno);
  }
  file_ = nullptr;
  return !failed_;
}

}  // namespace mppi::mcap
