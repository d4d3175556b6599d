#include "mppi/mcap/reader.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#ifdef MPPI_MCAP_ZSTD
#include <zstd.h>
#endif

namespace mppi::mcap {

namespace {

constexpr std::uint64_t kMaxChunk = std::uint64_t{256} << 20;

/// Bounds-checked little-endian reads over [p, end).
struct Cursor {
  const unsigned char* p;
  const unsigned char* end;
  bool ok = true;
  std::uint64_t left() const { return ok ? static_cast<std::uint64_t>(end - p) : 0; }
  template <class T>
  T num() {
    if (left() < sizeof(T)) { ok = false; return 0; }
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<T>(p[i]) << (8 * i));
    p += sizeof(T);
    return v;
  }
  std::string bytes(std::uint64_t n) {
    if (left() < n) { ok = false; return {}; }
    std::string s(reinterpret_cast<const char*>(p), n);
    p += n;
    return s;
  }
  std::string str() { return bytes(num<std::uint32_t>()); }
};

struct Reader {
  const ReadVisitor& v;
  ReadResult r;
  /// One record's content; false: malformed (stop).
  bool record(std::uint8_t op, Cursor c, bool in_chunk, bool deliver = true) {
    switch (op) {
      case 0x01: {  // Header
        if (in_chunk) return false;
        const std::string profile = c.str(), library = c.str();
        if (!c.ok) return false;
        if (deliver && v.header) v.header(profile, library);
        return true;
      }
      case 0x03: {  // Schema
        const auto id = c.num<std::uint16_t>();
        const std::string name = c.str(), encoding = c.str(), data = c.str();
        if (!c.ok) return false;
        if (deliver && v.schema) v.schema(id, name, encoding, data);
        return true;
      }
      case 0x04: {  // Channel
        const auto id = c.num<std::uint16_t>(), schema = c.num<std::uint16_t>();
        const std::string topic = c.str(), enc = c.str(), map = c.str();
        if (!c.ok) return false;
        Metadata md;
        Cursor m{reinterpret_cast<const unsigned char*>(map.data()),
                 reinterpret_cast<const unsigned char*>(map.data()) + map.size()};
        while (m.ok && m.left() > 0) {
          std::string k = m.str(), val = m.str();
          if (m.ok) md.emplace_back(std::move(k), std::move(val));
        }
        if (!m.ok) return false;
        if (deliver && v.channel) v.channel(id, schema, topic, enc, md);
        return true;
      }
      case 0x05: {  // Message
        const auto ch = c.num<std::uint16_t>();
        const auto seq = c.num<std::uint32_t>();
        const auto log = c.num<std::uint64_t>(), pub = c.num<std::uint64_t>();
        if (!c.ok) return false;
        if (deliver) {
          if (v.message) v.message(ch, seq, log, pub, c.p, static_cast<std::size_t>(c.left()));
          ++r.messages;
        }
        return true;
      }
      case 0x06: {  // Chunk
        if (in_chunk) return false;
        c.num<std::uint64_t>();
        c.num<std::uint64_t>();
        const auto size = c.num<std::uint64_t>();
        const auto crc = c.num<std::uint32_t>();
        const std::string compression = c.str();
        const auto len = c.num<std::uint64_t>();
        // No more memory than the input justifies: at most 256 MB, and a ratio no real chunk reaches.
        if (!c.ok || len > c.left() || size > kMaxChunk || size > len * 4096 + 65536) return false;
        std::string plain;
        if (compression.empty()) {
          if (len != size) return false;
          plain.assign(reinterpret_cast<const char*>(c.p), len);
#ifdef MPPI_MCAP_ZSTD
        } else if (compression == "zstd") {
          plain.resize(size);
          const std::size_t n = ZSTD_decompress(plain.data(), plain.size(), c.p, len);
          if (ZSTD_isError(n) || n != size) return false;
#endif
        } else {
          return false;  // a compression this build cannot read
        }
        if (crc != 0 && crc32_update(0, plain.data(), plain.size()) != crc) return false;
        // The chunk's records, all or nothing: checked first, then delivered.
        for (const bool pass : {false, true}) {
          if (pass && !deliver) break;
          Cursor in{reinterpret_cast<const unsigned char*>(plain.data()),
                    reinterpret_cast<const unsigned char*>(plain.data()) + plain.size()};
          while (in.left() > 0) {
            const auto iop = in.num<std::uint8_t>();
            const auto ilen = in.num<std::uint64_t>();
            if (!in.ok || ilen > in.left()) return false;
            if (!record(iop, Cursor{in.p, in.p + ilen}, true, pass)) return false;
            in.p += ilen;
          }
        }
        ++r.chunks;
        return true;
      }
      default:
        return true;  // indexes, attachments, metadata, statistics: not needed to recover
    }
  }
};

}  // namespace

ReadResult read_records(const std::string& bytes, const ReadVisitor& visitor) {
  Reader rd{visitor, {}};
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  Cursor c{b, b + bytes.size()};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), "\x89MCAP0\r\n", 8) != 0) {
    rd.r.stop = "not an MCAP file (no magic)";
    return rd.r;
  }
  c.p += 8;
  bool first = true;
  while (true) {
    rd.r.end = static_cast<std::uint64_t>(c.p - b);
    if (c.left() == 0) { rd.r.stop = "the file ends before its DataEnd record"; break; }
    const auto op = c.num<std::uint8_t>();
    const auto len = c.num<std::uint64_t>();
    if (!c.ok || len > c.left()) { rd.r.stop = "the last record is cut short"; break; }
    if (first && op != 0x01) { rd.r.stop = "the first record is not a Header"; break; }
    first = false;
    if (op == 0x0F) { rd.r.complete = true; rd.r.stop.clear(); break; }  // DataEnd: the rest is the summary
    if (!rd.record(op, Cursor{c.p, c.p + len}, false)) {
      rd.r.stop = "record 0x" + std::string(1, "0123456789abcdef"[op >> 4]) + "0123456789abcdef"[op & 15] +
                  " is malformed (bad length, CRC or compression)";
      break;
    }
    c.p += len;
  }
  return rd.r;
}

bool recover(const std::string& in, const std::string& out, ReadResult* result, std::string* error) {
  std::ifstream f(in, std::ios::binary);
  if (!f) {
    if (error) *error = "cannot read '" + in + "': " + std::strerror(errno);
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string bytes = ss.str();
  Writer w;
  std::map<std::uint16_t, std::uint16_t> schemas, channels;
  std::string why;
  bool opened = false;
  ReadVisitor v;
  v.header = [&](const std::string& profile, const std::string& library) {
    WriterOptions o;
    o.profile = profile;
    o.library = library;
    opened = w.open(out, o, &why);
  };
  v.schema = [&](std::uint16_t id, const std::string& name, const std::string& enc, const std::string& data) {
    if (opened && !schemas.count(id)) schemas[id] = w.add_schema(name, enc, data);
  };
  v.channel = [&](std::uint16_t id, std::uint16_t schema, const std::string& topic, const std::string& enc,
                  const Metadata& md) {
    if (!opened || channels.count(id)) return;
    const auto s = schemas.find(schema);
    channels[id] = w.add_channel(s == schemas.end() ? 0 : s->second, topic, enc, md);
  };
  v.message = [&](std::uint16_t ch, std::uint32_t, std::uint64_t log, std::uint64_t pub, const std::uint8_t* d,
                  std::size_t n) {
    const auto c = channels.find(ch);
    if (opened && c != channels.end()) w.write(c->second, log, pub, d, n);
  };
  const ReadResult r = read_records(bytes, v);
  if (result) *result = r;
  if (!opened) {
    if (error) *error = !why.empty() ? why : "'" + in + "': " + r.stop;
    return false;
  }
  if (!w.close()) {
    if (error) *error = w.error();
    return false;
  }
  return true;
}

}  // namespace mppi::mcap
