// params.cpp - parameter declarations of the costmap library's groups.
#include "mppi/costmap2d/params.hpp"

#include <cmath>

namespace mppi {
namespace costmap2d {

void declare_inflation_params(ParameterDeclarer& d, InflationParams* p, const std::string& prefix) {
  const InflationParams def;
  d.add(prefix + "inflation_radius", &p->inflation_radius, def.inflation_radius)
      .at_least(0.0)
      .unit("m")
      .describe("radius around lethal cells that gets an inflation cost (Nav2's inflation_radius)");
  d.add(prefix + "cost_scaling_factor", &p->cost_scaling_factor, def.cost_scaling_factor)
      .at_least(0.0)
      .unit("1/m")
      .describe("exponential decay of the cost beyond the inscribed radius");
  d.add(prefix + "inscribed_radius", &p->inscribed_radius, def.inscribed_radius)
      .at_least(0.0)
      .unit("m")
      .describe("the footprint's inscribed radius: closer cells get 253 (<= inflation_radius)");
  d.add(prefix + "inflate_unknown", &p->inflate_unknown, def.inflate_unknown)
      .describe("unknown cells take any inflation cost (else only 253 and 254)");
  d.add(prefix + "inflate_around_unknown", &p->inflate_around_unknown, def.inflate_around_unknown)
      .describe("unknown cells are inflated like lethal ones");
}

void declare_static_layer_params(ParameterDeclarer& d, StaticLayerOptions* o, const std::string& prefix) {
  const StaticLayerOptions def;
  d.add(prefix + "lethal_threshold", &o->lethal_threshold, def.lethal_threshold)
      .range(0, 100)
      .describe("occupancy (0..100) at or above which a cell is lethal");
  d.add(prefix + "unknown_cost_value", &o->unknown_cost_value, def.unknown_cost_value)
      .range(-1, 255)
      .describe("occupancy value meaning unknown (-1: the OccupancyGrid's)");
  d.add(prefix + "trinary_costmap", &o->trinary_costmap, def.trinary_costmap)
      .describe("free/lethal/unknown only; false grades values below lethal_threshold");
  d.add(prefix + "track_unknown_space", &o->track_unknown_space, def.track_unknown_space)
      .describe("unknown cells stay unknown (255); false makes them free");
}

void declare_occupancy_params(ParameterDeclarer& d, OccupancyOptions* o, const std::string& prefix) {
  d.add_enum<UnknownPolicy>(prefix + "unknown_cells", &o->unknown, OccupancyOptions{}.unknown,
                            {{"free", UnknownPolicy::kFree},
                             {"unknown", UnknownPolicy::kUnknown},
                             {"lethal", UnknownPolicy::kLethal}})
      .describe("costmap value of the occupancy grid's unknown cells");
}

void declare_planner_params(ParameterDeclarer& d, PlannerParams* p, const std::string& prefix) {
  const PlannerParams def;
  d.add_enum<PlannerAlgorithm>(prefix + "algorithm", &p->algorithm, def.algorithm,
                               {{"astar", PlannerAlgorithm::kAStar},
                                {"theta_star", PlannerAlgorithm::kThetaStar}})
      .describe("A* on the 8-connected grid or any-angle Theta*");
  d.add(prefix + "cost_penalty", &p->cost_penalty, def.cost_penalty)
      .at_least(0.0)
      .describe("weight of cell values in the traversal cost (0: shortest path)");
  d.add(prefix + "lethal_cost", &p->lethal_cost, def.lethal_cost)
      .range(1, 254)
      .describe("cells at or above this value (255 aside) are obstacles");
  d.add_enum<UnknownSpace>(prefix + "unknown_space", &p->unknown, def.unknown,
                           {{"free", UnknownSpace::kFree},
                            {"costly", UnknownSpace::kCostly},
                            {"forbidden", UnknownSpace::kForbidden}})
      .describe("how the planner treats unknown (255) cells");
  d.add(prefix + "unknown_cost", &p->unknown_cost, def.unknown_cost)
      .range(0, 252)
      .describe("value an unknown cell counts as when unknown_space is costly");
  d.add(prefix + "max_expansions", &p->max_expansions, def.max_expansions)
      .at_least(0)
      .describe("most nodes expanded per plan (0: no limit)");
}

void declare_footprint_params(ParameterDeclarer& d, FootprintParams* p, const std::string& prefix) {
  const FootprintParams def;
  d.add(prefix + "footprint", &p->footprint, def.footprint)
      .unit("m")
      .describe("robot outline [[x, y], ...] in the robot frame (x forward); empty: a circle of robot_radius");
  d.add(prefix + "robot_radius", &p->robot_radius, def.robot_radius)
      .positive()
      .unit("m")
      .describe("radius of a circular robot (used when footprint is empty)");
}

bool make_footprint(const FootprintParams& p, Polygon* polygon, double* inscribed, double* circumscribed,
                    std::string* error) {
  polygon->clear();
  if (p.footprint.empty()) {
    if (!(std::isfinite(p.robot_radius) && p.robot_radius > 0.0)) {
      if (error) *error = "robot_radius " + std::to_string(p.robot_radius) + ": must be finite and > 0";
      return false;
    }
    *inscribed = *circumscribed = p.robot_radius;
    return true;
  }
  Polygon fp;
  for (std::size_t i = 0; i < p.footprint.size(); ++i) {
    if (p.footprint[i].size() != 2) {
      if (error)
        *error = "footprint point " + std::to_string(i) + " has " + std::to_string(p.footprint[i].size()) +
                 " coordinates: each point is [x, y]";
      return false;
    }
    fp.push_back({p.footprint[i][0], p.footprint[i][1]});
  }
  if (!validate_footprint(fp, error)) return false;
  footprint_radii(fp, inscribed, circumscribed);
  *polygon = std::move(fp);
  return true;
}

}  // namespace costmap2d
}  // namespace mppi
