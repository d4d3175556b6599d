#include "mppi/foxglove/client_messages.hpp"

#include <nlohmann/json.hpp>

namespace mppi::foxglove {

namespace {
bool u32(const nlohmann::json& v, std::uint32_t* out) {
  if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xFFFFFFFFu) return false;
  *out = static_cast<std::uint32_t>(v.get<std::uint64_t>());
  return true;
}
}  // namespace

ClientRequest parse_client_message(const std::string& text) {
  ClientRequest r;
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    r.statuses.emplace_back(2, "not a JSON object with an \"op\": ignored");
    return r;
  }
  const std::string op = j["op"].get<std::string>();
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      r.statuses.emplace_back(2, "subscribe: \"subscriptions\" must be an array");
      return r;
    }
    for (const auto& s : j["subscriptions"]) {
      std::uint32_t id = 0, channel = 0;
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !u32(s["id"], &id) ||
          !u32(s["channelId"], &channel)) {
        r.statuses.emplace_back(2, "subscribe: each subscription needs \"id\" and \"channelId\" (uint32)");
        continue;
      }
      r.subscribe.emplace_back(id, channel);
    }
  } else if (op == "unsubscribe") {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      r.statuses.emplace_back(2, "unsubscribe: \"subscriptionIds\" must be an array");
      return r;
    }
    for (const auto& v : j["subscriptionIds"]) {
      std::uint32_t id = 0;
      if (!u32(v, &id)) {
        r.statuses.emplace_back(1, "unsubscribe: unknown subscription " + v.dump());
        continue;
      }
      r.unsubscribe.push_back(id);
    }
  } else {
    std::string shown = op.substr(0, 64);
    for (char& c : shown)
      if (static_cast<unsigned char>(c) < 0x20) c = '?';
    r.statuses.emplace_back(1, "unsupported op '" + shown + "'");
  }
  return r;
}

}  // namespace mppi::foxglove
