// The tiny OctoMap tree committed as tests/data/maps/tiny.bt (made by
// mppi_make_tiny_octree): a 2 x 2 x 1 m block at 0.25 m, the lower half
// (z < 0.5) observed free, an occupied pillar [0.5, 1) x [0.5, 1) x [0, 1),
// the rest unobserved.
#pragma once

#include <octomap/OcTree.h>

#include <string>

namespace maps_test {

inline bool write_tiny_octree(const std::string& path) {
  octomap::OcTree tree(0.25);
  for (double z = 0.125; z < 1.0; z += 0.25)
    for (double y = 0.125; y < 2.0; y += 0.25)
      for (double x = 0.125; x < 2.0; x += 0.25) {
        const bool pillar = x > 0.5 && x < 1.0 && y > 0.5 && y < 1.0;
        if (pillar) tree.updateNode(octomap::point3d(x, y, z), true);
        else if (z < 0.5) tree.updateNode(octomap::point3d(x, y, z), false);
      }
  tree.updateInnerOccupancy();
  return tree.writeBinary(path);
}

}  // namespace maps_test
