// mppi/ground_world/forest.hpp - seeded random forests of circular trunks.
//
// Part of the ground world library (libs/ground_world, docs/ground_world.md).
// A forest is round(density * area) trees placed by sequential rejection
// sampling: candidate i gets its centre uniform over the area and its radius
// uniform in [r_min, r_max]; it is kept when its trunk keeps min_gap from
// every tree kept so far and stays out of every keep-out disc. The numbers
// come from Philox4x32-10 (mppi/philox.hpp) with key = seed and counter
// {lo32(i), hi32(i), 0x464F5245 ("FORE"), 0}: words (r0, r1) give the x
// uniform, (r2, r3) the y uniform, and the counter with last word 1 gives the
// radius uniform from its (r0, r1); a uniform from two words (a, b) is
// ((a >> 5) * 2^26 + (b >> 6)) * 2^-53 in [0, 1). The same seed gives the
// same forest with every compiler and standard library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/ground_world/shapes.hpp"
#include "mppi/ground_world/world2d.hpp"

namespace mppi {
namespace ground_world {

/// A disc that no trunk may enter (around a start or a goal).
struct KeepOut {
  Vec2 center;
  double radius = 0.0;  ///< [m], >= 0
};

struct ForestParams {
  Rect area;                    ///< where the trunk centres lie [m]
  double density = 0.1;         ///< trees per square metre of `area` (>= 0)
  double r_min = 0.25;          ///< smallest trunk radius [m] (> 0)
  double r_max = 0.5;           ///< largest trunk radius [m] (>= r_min)
  double min_gap = 0.0;         ///< least free distance between two trunks [m] (>= 0)
  std::vector<KeepOut> keep_out;
  std::uint64_t seed = 0;
  /// Candidates drawn per requested tree before giving up (>= 1).
  int max_candidates_per_tree = 200;
  /// Ranges and finiteness of every field; one-line "parameter: cause; fix" otherwise.
  bool validate(std::string* error) const;
};

struct Forest {
  std::vector<Circle> trees;   ///< in the order they were placed
  std::size_t requested = 0;   ///< round(density * area)
  std::size_t candidates = 0;  ///< candidates drawn
};

/// Generates the forest. False + a one-line reason when the parameters are
/// invalid or fewer than `requested` trees fit within the candidate budget
/// (density too high for the radii, gap and keep-outs); *out is then left unchanged.
bool generate_forest(const ForestParams& params, Forest* out, std::string* error);

/// Adds the trees to the world as circles and rebuilds its index; returns the
/// id of the first one (World2D::kNone when the forest is empty).
int add_forest(const Forest& forest, World2D* world);

/// The forest's uniform in [0, 1) for candidate `index`, word pair `slot`
/// (0: x, 1: y, 2: radius); exposed for tests and for tools that reproduce a forest.
double forest_uniform(std::uint64_t seed, std::uint64_t index, int slot);

}  // namespace ground_world
}  // namespace mppi
