// Untrusted text (a frame id from the network, a name in a file) made safe
// for one log line: at most a given number of bytes, every byte outside
// printable ASCII (control characters, line breaks, escape sequences, UTF-8)
// written as \xNN, and the length of what was cut off.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace mppi {

/// Default bound of log_text(): bytes of the input shown.
constexpr std::size_t kLogTextMaxBytes = 64;

/// `s` escaped and bounded: "abc", "a\x0Ab", or "aaaa... (1048576 bytes)".
inline std::string log_text(const std::string& s, std::size_t max_bytes = kLogTextMaxBytes) {
  std::string out;
  const std::size_t n = s.size() < max_bytes ? s.size() : max_bytes;
  out.reserve(n + 24);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    }
  }
  if (s.size() > n) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

}  // namespace mppi
