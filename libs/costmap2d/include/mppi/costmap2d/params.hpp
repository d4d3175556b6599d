// mppi/costmap2d/params.hpp - the library's parameters declared for a plugin
// (mppi/parameters.hpp), with Nav2's names, types, ranges and units.
//
// Each declare_* adds the parameters of one group, named prefix + name (e.g.
// prefix "global_" gives "global_inflation_radius"). Ranges of single
// values are checked by the core when the YAML is applied; constraints across
// parameters (inscribed_radius <= inflation_radius, a simple footprint) are
// checked by the structs' validate() / make_footprint(), which a plugin calls
// in its initialisation.
#pragma once

#include <string>

#include "mppi/costmap2d/footprint.hpp"
#include "mppi/costmap2d/inflation.hpp"
#include "mppi/costmap2d/map_io.hpp"
#include "mppi/costmap2d/occupancy.hpp"
#include "mppi/costmap2d/planner.hpp"
#include "mppi/parameters.hpp"

namespace mppi {
namespace costmap2d {

/// inflation_radius [m], cost_scaling_factor [1/m], inscribed_radius [m],
/// inflate_unknown, inflate_around_unknown.
void declare_inflation_params(ParameterDeclarer& d, InflationParams* p, const std::string& prefix = "");

/// lethal_threshold, unknown_cost_value, trinary_costmap, track_unknown_space.
void declare_static_layer_params(ParameterDeclarer& d, StaticLayerOptions* o,
                                 const std::string& prefix = "");

/// unknown_cells: free | unknown | lethal (the occupancy grid's unknown cells).
void declare_occupancy_params(ParameterDeclarer& d, OccupancyOptions* o, const std::string& prefix = "");

/// algorithm (astar | theta_star), cost_penalty, lethal_cost, unknown_space
/// (free | costly | forbidden), unknown_cost, max_expansions.
void declare_planner_params(ParameterDeclarer& d, PlannerParams* p, const std::string& prefix = "");

/// Nav2's robot shape: `footprint` (a list of [x, y] points [m], empty: use
/// the circle) and `robot_radius` [m].
struct FootprintParams {
  Matrix footprint;
  double robot_radius = 0.1;
};
void declare_footprint_params(ParameterDeclarer& d, FootprintParams* p, const std::string& prefix = "");

/// The robot's shape from FootprintParams: a validated polygon (empty for a
/// circle) and its inscribed / circumscribed radii (robot_radius for both
/// with a circle). One-line reason naming the parameter on failure.
bool make_footprint(const FootprintParams& p, Polygon* polygon, double* inscribed, double* circumscribed,
                    std::string* error);

}  // namespace costmap2d
}  // namespace mppi
