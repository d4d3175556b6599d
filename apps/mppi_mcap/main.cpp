// mppi_mcap recover IN OUT: a recording cut short (the process killed, the
// disk full) rewritten as a complete, indexed MCAP file with every schema,
// channel and message of its complete chunks (docs/observability.md).
// Exit codes: 0 written (also when IN was complete), 1 nothing readable or OUT
// not written, 2 bad command line.
#include <cstdio>
#include <cstring>
#include <string>

#include "mppi/mcap/reader.hpp"

int main(int argc, char** argv) {
  if (argc != 4 || std::strcmp(argv[1], "recover") != 0) {
    std::fprintf(stderr,
                 "usage: mppi_mcap recover IN.mcap OUT.mcap\n"
                 "  rewrites a recording cut short as a complete, indexed file (its complete chunks)\n");
    return argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) ? 0 : 2;
  }
  const std::string in = argv[2], out = argv[3];
  if (in == out) {
    std::fprintf(stderr, "mppi_mcap: OUT must not be IN ('%s')\n", in.c_str());
    return 2;
  }
  mppi::mcap::ReadResult r;
  std::string error;
  if (!mppi::mcap::recover(in, out, &r, &error)) {
    std::fprintf(stderr, "mppi_mcap: %s\n", error.c_str());
    return 1;
  }
  if (r.complete)
    std::printf("%s: complete; %s: %llu messages, %llu chunks\n", in.c_str(), out.c_str(),
                static_cast<unsigned long long>(r.messages), static_cast<unsigned long long>(r.chunks));
  else
    std::printf("%s: %s at byte %llu; %s: %llu messages of %llu complete chunks\n", in.c_str(), r.stop.c_str(),
                static_cast<unsigned long long>(r.end), out.c_str(), static_cast<unsigned long long>(r.messages),
                static_cast<unsigned long long>(r.chunks));
  return 0;
}
