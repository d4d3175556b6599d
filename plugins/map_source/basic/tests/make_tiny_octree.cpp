// Writes tests/data/maps/tiny.bt:  mppi_make_tiny_octree <output.bt>
#include <cstdio>

#include "tiny_octree.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output.bt>\n", argv[0]);
    return 2;
  }
  if (!maps_test::write_tiny_octree(argv[1])) {
    std::fprintf(stderr, "%s: cannot write\n", argv[1]);
    return 1;
  }
  return 0;
}
