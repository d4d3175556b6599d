// libFuzzer target: the OctoMap .bt reader of the grid_file map source. The
// bounded iterative check (check_octomap_binary) runs on arbitrary bytes; a
// stream it accepts is read by liboctomap (when built with it), which must
// then build a tree of exactly the checked node count, at most 16 levels deep.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "octomap_stream.hpp"

#ifdef MPPI_MAPS_WITH_OCTOMAP
#include <octomap/OcTree.h>

#include <sstream>
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  mppi::maps::OctomapStream s;
  std::string error;
  if (!mppi::maps::check_octomap_binary(bytes, "fuzz.bt", &s, &error)) {
    if (error.empty() || error.find('\n') != std::string::npos) std::abort();  // one-line error required
    if (error.rfind("fuzz.bt: byte offset ", 0) != 0) std::abort();            // names the file and the offset
    return 0;
  }
  if (s.nodes == 0 || s.nodes > mppi::maps::kMaxOctomapNodes || !(s.resolution > 0.0)) std::abort();
  if (s.nodes > 1 + 4 * size) std::abort();  // every 2 bytes of input declare at most 8 nodes
#ifdef MPPI_MAPS_WITH_OCTOMAP
  octomap::OcTree tree(0.1);
  std::istringstream in(s.canonical);
  if (!tree.readBinary(in)) std::abort();
  if (tree.size() != s.nodes) std::abort();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    if (it.getDepth() > static_cast<unsigned>(mppi::maps::kOctomapTreeDepth)) std::abort();
#endif
  return 0;
}
