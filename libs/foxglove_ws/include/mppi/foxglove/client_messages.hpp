// mppi/foxglove/client_messages.hpp - what a Foxglove WebSocket client may
// send (text frames, JSON), parsed without trusting it: subscribe
// ({"op":"subscribe","subscriptions":[{"id":N,"channelId":C}]}) and
// unsubscribe ({"op":"unsubscribe","subscriptionIds":[N]}); anything else is
// turned into the status messages (level, text) the server answers with.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mppi::foxglove {

struct ClientRequest {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscribe;  ///< (subscription id, channel id)
  std::vector<std::uint32_t> unsubscribe;                          ///< subscription ids
  std::vector<std::pair<int, std::string>> statuses;               ///< level (1 warning, 2 error), message
};

/// Never throws; `text` may be any bytes.
ClientRequest parse_client_message(const std::string& text);

}  // namespace mppi::foxglove
