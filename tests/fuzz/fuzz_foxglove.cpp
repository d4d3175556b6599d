// libFuzzer target: parse_client_message, the Foxglove WebSocket server's
// reader of what clients send (any bytes in a text frame). It must never
// crash, throw or hang; every refusal is a one-line status of level 1 or 2,
// and what it accepts is exactly what the input asked for.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "mppi/foxglove/client_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const mppi::foxglove::ClientRequest r = mppi::foxglove::parse_client_message(text);
  for (const auto& s : r.statuses) {
    if (s.first != 1 && s.first != 2) std::abort();
    if (s.second.empty()) std::abort();
  }
  // Each accepted subscription or id needs at least a few bytes of input.
  if ((r.subscribe.size() + r.unsubscribe.size()) * 2 > size) std::abort();
  return 0;
}
