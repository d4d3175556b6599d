// Parameter declarations: names, ranges, and values reaching the structs.
#include <gtest/gtest.h>

#include "mppi/costmap2d/params.hpp"

using namespace mppi::costmap2d;

namespace {
const mppi::ParamSpec& spec(const mppi::ParameterDeclarer& d, const std::string& n) {
  const mppi::ParamSpec* s = d.find(n);
  if (!s) throw std::runtime_error("no parameter " + n);
  return *s;
}
}  // namespace

TEST(Params, InflationAndPlannerReachTheirStructs) {
  mppi::ParameterDeclarer d;
  InflationParams ip;
  PlannerParams pp;
  StaticLayerOptions so;
  OccupancyOptions oo;
  declare_inflation_params(d, &ip, "global_");
  declare_planner_params(d, &pp, "planner.");
  declare_static_layer_params(d, &so);
  declare_occupancy_params(d, &oo);
  std::string err;
  const auto& r = spec(d, "global_inflation_radius");
  EXPECT_EQ(r.unit, "m");
  EXPECT_FALSE(r.IsValid(mppi::ParamValue(-0.1), &err));
  ASSERT_TRUE(r.IsValid(mppi::ParamValue(0.8), &err)) << err;
  r.assign(mppi::ParamValue(0.8));
  EXPECT_DOUBLE_EQ(ip.inflation_radius, 0.8);
  spec(d, "global_cost_scaling_factor").assign(mppi::ParamValue(2.5));
  EXPECT_DOUBLE_EQ(ip.cost_scaling_factor, 2.5);
  const auto& algo = spec(d, "planner.algorithm");
  EXPECT_FALSE(algo.IsValid(mppi::ParamValue(std::string("dijkstra")), &err));
  algo.assign(mppi::ParamValue(std::string("theta_star")));
  EXPECT_EQ(pp.algorithm, PlannerAlgorithm::kThetaStar);
  spec(d, "planner.unknown_space").assign(mppi::ParamValue(std::string("costly")));
  EXPECT_EQ(pp.unknown, UnknownSpace::kCostly);
  EXPECT_FALSE(spec(d, "planner.lethal_cost").IsValid(mppi::ParamValue(std::int64_t{255}), &err));
  spec(d, "planner.max_expansions").assign(mppi::ParamValue(std::int64_t{1000}));
  EXPECT_EQ(pp.max_expansions, 1000);
  EXPECT_FALSE(spec(d, "lethal_threshold").IsValid(mppi::ParamValue(std::int64_t{101}), &err));
  spec(d, "unknown_cells").assign(mppi::ParamValue(std::string("lethal")));
  EXPECT_EQ(oo.unknown, UnknownPolicy::kLethal);
}

TEST(Params, FootprintFromParameters) {
  mppi::ParameterDeclarer d;
  FootprintParams fp;
  declare_footprint_params(d, &fp);
  Polygon poly;
  double ins = 0, circ = 0;
  std::string err;
  ASSERT_TRUE(make_footprint(fp, &poly, &ins, &circ, &err)) << err;  // circle by default
  EXPECT_TRUE(poly.empty());
  EXPECT_DOUBLE_EQ(ins, 0.1);
  spec(d, "footprint").assign(mppi::ParamValue(mppi::Matrix{{0.4, 0.2}, {0.4, -0.2}, {-0.4, -0.2}, {-0.4, 0.2}}));
  ASSERT_TRUE(make_footprint(fp, &poly, &ins, &circ, &err)) << err;
  EXPECT_EQ(poly.size(), 4u);
  EXPECT_DOUBLE_EQ(ins, 0.2);
  EXPECT_DOUBLE_EQ(circ, std::hypot(0.4, 0.2));
  fp.footprint = {{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  EXPECT_FALSE(make_footprint(fp, &poly, &ins, &circ, &err));
  EXPECT_NE(err.find("intersect"), std::string::npos) << err;
  fp.footprint = {{0, 0}, {1, 1, 2}, {1, 0}};
  EXPECT_FALSE(make_footprint(fp, &poly, &ins, &circ, &err));
  EXPECT_NE(err.find("point 1 has 3 coordinates"), std::string::npos) << err;
}
