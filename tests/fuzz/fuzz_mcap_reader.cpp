// libFuzzer target: mppi::mcap::read_records, the reader behind
// `mppi_mcap recover`, on arbitrary bytes. It must never crash, hang or read
// out of bounds; what it delivers must lie inside the input (a message's
// bytes within the decompressed chunk or the file), and it stops with a reason
// unless it reached DataEnd.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "mppi/mcap/reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  std::uint64_t delivered = 0, payload = 0;
  mppi::mcap::ReadVisitor v;
  v.message = [&](std::uint16_t, std::uint32_t, std::uint64_t, std::uint64_t, const std::uint8_t* d, std::size_t n) {
    ++delivered;
    for (std::size_t i = 0; i < n; ++i) payload += d[i];  // touches every byte (ASan checks the bounds)
  };
  v.schema = [](std::uint16_t, const std::string& a, const std::string& b, const std::string& c) {
    if (a.size() + b.size() + c.size() > std::size_t{1} << 30) std::abort();
  };
  const mppi::mcap::ReadResult r = mppi::mcap::read_records(bytes, v);
  if (r.messages != delivered) std::abort();
  if (r.end > size) std::abort();
  if (r.complete != r.stop.empty()) std::abort();
  (void)payload;
  return 0;
}
