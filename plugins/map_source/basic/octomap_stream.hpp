// A bounded, iterative check of an OctoMap binary tree file (.bt) before
// liboctomap reads it. liboctomap's reader recurses once per "inner node"
// code without a depth limit, so a crafted stream (a valid header, then a long
// run of 0xFF bytes) overflows the stack. This checker walks the node stream
// with an explicit stack, refuses any tree deeper than OctoMap's 16 levels, a
// truncated stream, trailing bytes, a node count other than the header's, and
// limits the size of the tree; it then builds the canonical stream (header
// written by this code + the checked node bytes) that liboctomap is given.
#pragma once

#include <cstddef>
#include <string>

namespace mppi {
namespace maps {

struct OctomapStream {
  std::string canonical;    ///< "# Octomap OcTree binary file\nid ..\nsize ..\nres ..\ndata\n" + nodes
  double resolution = 0.0;  ///< the header's leaf edge (m)
  std::size_t nodes = 0;    ///< nodes of the tree (root included), as liboctomap counts them
  std::size_t data_offset = 0;  ///< byte offset of the first node in the file
};

/// OctoMap trees have 16 levels below the root.
constexpr int kOctomapTreeDepth = 16;
/// Largest .bt file read (bytes) and largest tree (nodes) built from one.
constexpr std::size_t kMaxOctomapFileBytes = std::size_t{256} << 20;
constexpr std::size_t kMaxOctomapNodes = std::size_t{1} << 25;

/// Checks `bytes` (the whole content of the file `name`). On failure *error is
/// one line: "<name>: byte offset <n>: <cause>; <fix>".
bool check_octomap_binary(const std::string& bytes, const std::string& name, OctomapStream* out,
                          std::string* error);

}  // namespace maps
}  // namespace mppi
