// mppi/costmap2d/inflation.hpp - Nav2's inflation layer with exact distances.
//
// Sources are the LETHAL_OBSTACLE cells of the input map (and NO_INFORMATION
// cells when inflate_around_unknown). For every cell, d is the exact Euclidean
// distance in cells between its centre and the nearest source centre
// (computed with an exact squared distance transform). The inflation cost is
// Nav2's InflationLayer::computeCost:
//   d == 0                          -> LETHAL_OBSTACLE (254)
//   d * resolution <= inscribed_radius -> INSCRIBED_INFLATED_OBSTACLE (253)
//   else  (uint8) (252 * exp(-cost_scaling_factor * (d * resolution - inscribed_radius)))
//         (truncation, as Nav2's static_cast<unsigned char>)
// applied where d <= cell_inflation_radius = ceil(inflation_radius / resolution)
// (Nav2's Costmap2D::cellDistance; cells farther get no inflation cost).
// Combination with the input value v, as Nav2's updateCosts:
//   v == NO_INFORMATION: cost if (inflate_unknown ? cost > 0 : cost >= 253), else 255
//   otherwise          : max(v, cost)
// Nav2 propagates distances by a breadth-first wave from the sources, which
// is approximate; here the distance is exact, so costs can differ from
// Nav2's by the wave's error (at most a few units of cost near diagonals).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"

namespace mppi {
namespace costmap2d {

struct InflationParams {
  double inflation_radius = 0.55;     ///< [m] Nav2 default; >= 0
  double cost_scaling_factor = 10.0;  ///< [1/m] Nav2 default; >= 0
  double inscribed_radius = 0.0;      ///< [m] the footprint's inscribed radius; >= 0
  bool inflate_unknown = false;        ///< unknown cells take any inflation cost > 0
  bool inflate_around_unknown = false; ///< unknown cells are sources too
  /// Finite values, each >= 0, inscribed_radius <= inflation_radius, the
  /// inflation radius at most 1e4 cells at `resolution` (when > 0). One-line
  /// reason naming the parameter on failure.
  bool validate(std::string* error, double resolution = 0.0) const;
};

/// Nav2's computeCost(distance in cells) for the given parameters.
std::uint8_t inflation_cost(double distance_cells, double resolution, const InflationParams& p);

class InflationLayer {
 public:
  InflationLayer() = default;
  /// Throws std::invalid_argument with validate()'s reason.
  explicit InflationLayer(const InflationParams& p);
  void set_params(const InflationParams& p);
  const InflationParams& params() const { return p_; }
  /// ceil(inflation_radius / resolution) for the map last inflated.
  int cell_inflation_radius() const { return cell_radius_; }

  /// Full recompute: *out takes in's geometry and outside value and gets every
  /// cell; everything is recorded dirty in *out. Allocates only when the map
  /// grows beyond what this layer has seen.
  void inflate(const Costmap2D& in, Costmap2D* out);
  /// Incremental: `changed` are the windows of `in` changed since *out was last
  /// computed from it (e.g. in.dirty_windows()). Recomputes only each window
  /// grown by the inflation radius and records those windows dirty in *out.
  /// Same result as inflate(). Falls back to inflate() if *out's geometry
  /// differs from in's.
  void update(const Costmap2D& in, const std::vector<Window>& changed, Costmap2D* out);
  void update(const Costmap2D& in, const Window& changed, Costmap2D* out);
  /// From in's own change record: inflate() when in.all_dirty(), else
  /// update(in, in.dirty_windows(), out). The caller clears in's changes.
  void update(const Costmap2D& in, Costmap2D* out);

 private:
  void prepare(double resolution);
  void recompute(const Costmap2D& in, const Window& target, Costmap2D* out);
  bool is_source(std::uint8_t v) const {
    return v == LETHAL_OBSTACLE || (p_.inflate_around_unknown && v == NO_INFORMATION);
  }

  InflationParams p_;
  double prepared_resolution_ = -1.0;
  int cell_radius_ = 0;
  std::vector<std::uint8_t> cost_by_d2_;  // cost for squared distance 0..R^2
  // Distance transform buffers, reused.
  std::vector<std::int32_t> col_dist_;  // per-column distance to a source [cells]
  std::vector<double> f_, z_, col_;
  std::vector<int> v_;
};

}  // namespace costmap2d
}  // namespace mppi
