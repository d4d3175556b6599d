#include "octomap_stream.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace maps {

namespace {

const char kFirstLine[] = "# Octomap OcTree binary file";

bool fail(std::string* error, const std::string& name, std::size_t offset, const std::string& why) {
  if (error) *error = name + ": byte offset " + std::to_string(offset) + ": " + why;
  return false;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// Printable form of a header token for a message: at most 32 characters,
// anything outside printable ASCII as \xNN.
std::string shown(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 32; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    }
  }
  if (s.size() > 32) out += "...";
  return out;
}

}  // namespace

bool check_octomap_binary(const std::string& bytes, const std::string& name, OctomapStream* out,
                          std::string* error) {
  const std::string fix = "; write the map with OcTree::writeBinary()";
  if (bytes.compare(0, sizeof kFirstLine - 1, kFirstLine) != 0)
    return fail(error, name, 0, std::string("not a readable OctoMap binary tree (.bt): the file does not start with \"") + kFirstLine +
                                    "\"" + fix);
  // Header: one keyword line after another up to "data".
  std::size_t pos = bytes.find('\n');
  if (pos == std::string::npos) return fail(error, name, bytes.size(), "the header ends before \"data\"" + fix);
  ++pos;
  std::string id;
  bool have_size = false, have_res = false;
  unsigned long long size = 0;
  double res = 0.0;
  constexpr int kMaxHeaderLines = 64;
  for (int line = 0;; ++line) {
    if (line >= kMaxHeaderLines)
      return fail(error, name, pos, "the header has more than " + std::to_string(kMaxHeaderLines) + " lines" + fix);
    const std::size_t start = pos;
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) return fail(error, name, start, "the header ends before \"data\"" + fix);
    pos = eol + 1;
    std::size_t a = start;
    while (a < eol && is_space(bytes[a])) ++a;
    if (a == eol || bytes[a] == '#') continue;  // blank line or comment
    std::size_t b = a;
    while (b < eol && !is_space(bytes[b])) ++b;
    const std::string key = bytes.substr(a, b - a);
    while (b < eol && is_space(bytes[b])) ++b;
    std::size_t c = b;
    while (c < eol && !is_space(bytes[c])) ++c;
    const std::string value = bytes.substr(b, c - b);
    std::size_t d = c;
    while (d < eol && is_space(bytes[d])) ++d;
    if (key == "data") {
      if (b != eol) return fail(error, name, b, "unexpected text after \"data\"" + fix);
      break;
    }
    if (value.empty() || d != eol)
      return fail(error, name, a, "header line \"" + shown(key) + "\" needs exactly one value" + fix);
    char* end = nullptr;
    if (key == "id") {
      id = value;
    } else if (key == "size") {
      if (value[0] < '0' || value[0] > '9')
        return fail(error, name, b, "size \"" + shown(value) + "\" is not a node count" + fix);
      errno = 0;
      size = std::strtoull(value.c_str(), &end, 10);
      if (*end != '\0' || errno == ERANGE)
        return fail(error, name, b, "size \"" + shown(value) + "\" is not a node count" + fix);
      have_size = true;
    } else if (key == "res") {
      res = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !std::isfinite(res) || res < GridGeometry::kMinResolution ||
          res * (1 << kOctomapTreeDepth) > GridGeometry::kMaxCoordinate)
        return fail(error, name, b,
                    "res \"" + shown(value) + "\" must be a leaf edge in metres, at least " +
                        std::to_string(GridGeometry::kMinResolution) + " and small enough that the tree spans at most " +
                        std::to_string(static_cast<long long>(GridGeometry::kMaxCoordinate)) + " m" + fix);
      have_res = true;
    } else {
      return fail(error, name, a, "unknown header keyword \"" + shown(key) + "\"" + fix);
    }
  }
  if (id.empty()) return fail(error, name, pos, "the header has no \"id\" line" + fix);
  if (id != "OcTree" && id != "1")
    return fail(error, name, pos, "tree type \"" + shown(id) + "\" is not OcTree" + fix);
  if (!have_size || !have_res) return fail(error, name, pos, "the header lacks its \"size\" or \"res\" line" + fix);
  if (size == 0) return fail(error, name, pos, "the OctoMap tree is empty");
  if (size > kMaxOctomapNodes)
    return fail(error, name, pos,
                "the tree has " + std::to_string(size) + " nodes, more than the limit of " +
                    std::to_string(kMaxOctomapNodes) + "; prune the map or use a coarser resolution");

  // Nodes: two bytes each, two bits per child (00 none, 01 occupied leaf,
  // 10 free leaf, 11 inner node, read next in depth-first order).
  const std::size_t data_offset = pos;
  struct Frame {
    int depth;          // depth of the node whose inner children are pending
    int pending;        // inner children not read yet
  };
  std::vector<Frame> stack;
  stack.reserve(kOctomapTreeDepth + 1);
  std::size_t nodes = 1;  // the root
  int depth = 0;          // depth of the node read next
  for (;;) {
    if (bytes.size() - pos < 2)
      return fail(error, name, pos, "the tree ends early: the node at depth " + std::to_string(depth) +
                                        " is missing (truncated file)" + fix);
    int inner = 0, children = 0;
    for (int k = 0; k < 2; ++k) {
      const unsigned v = static_cast<unsigned char>(bytes[pos + k]);
      for (int i = 0; i < 4; ++i) {
        const unsigned code = (v >> (2 * i)) & 3u;
        if (code != 0) ++children;
        if (code == 3) ++inner;
      }
    }
    if (inner > 0 && depth + 1 >= kOctomapTreeDepth)
      return fail(error, name, pos, "a node at depth " + std::to_string(depth + 1) +
                                        " has children: an OctoMap tree is at most " +
                                        std::to_string(kOctomapTreeDepth) + " levels deep (corrupt or crafted file)");
    nodes += static_cast<std::size_t>(children);
    if (nodes > size)
      return fail(error, name, pos, "the tree has more nodes than the header's size " + std::to_string(size) + fix);
    pos += 2;
    if (inner > 0) stack.push_back({depth, inner});
    // Next node: the first pending inner child of the deepest open node.
    while (!stack.empty() && stack.back().pending == 0) stack.pop_back();
    if (stack.empty()) break;
    --stack.back().pending;
    depth = stack.back().depth + 1;
  }
  if (nodes != size)
    return fail(error, name, pos, "the tree has " + std::to_string(nodes) + " nodes, the header says " +
                                      std::to_string(size) + fix);
  if (pos != bytes.size())
    return fail(error, name, pos, std::to_string(bytes.size() - pos) + " bytes after the end of the tree" + fix);

  if (out) {
    char res_text[40];
    std::snprintf(res_text, sizeof res_text, "%.17g", res);
    out->canonical = std::string(kFirstLine) + "\nid OcTree\nsize " + std::to_string(size) + "\nres " + res_text +
                     "\ndata\n";
    out->canonical.append(bytes, data_offset, std::string::npos);
    out->resolution = res;
    out->nodes = nodes;
    out->data_offset = data_offset;
  }
  return true;
}

}  // namespace maps
}  // namespace mppi
