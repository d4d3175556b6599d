// The map source libraries through the registry: manifests, parameters, and a
// world -> map chain as the pipeline drives it (forest + fov_observer).
#include <gtest/gtest.h>

#include <string>

#include "common/maps_test_util.hpp"
#include "mppi/map_source.hpp"
#include "mppi/mission.hpp"
#include "mppi/registry.hpp"
#include "common/registry_options.hpp"

using mppi::Cell;
using mppi::InitContext;
using mppi::MapSource;
using mppi::ParameterDeclarer;
using mppi::PluginKind;
using maps_test::set_param;

TEST(MapPlugins, RegistryFindsAllFour) {
  mppi::Registry reg(mppi_test::build_tree_only());
  for (const char* name : {"forest", "ground_truth", "fov_observer", "grid_file"}) {
    const mppi::PluginInfo* info = reg.find(name);
    ASSERT_NE(info, nullptr) << name << " not found in the build tree";
    std::string err;
    auto p = reg.create_as<MapSource>(name, PluginKind::kMapSource, &err);
    ASSERT_NE(p, nullptr) << name << ": " << err;
    ParameterDeclarer d;
    p->declare_parameters(d);
    ASSERT_NE(d.find("outside"), nullptr) << name;
    for (const auto& s : d.specs()) EXPECT_FALSE(s->description.empty()) << name << "." << s->name;
  }
}

TEST(MapPlugins, ForestWorldFeedsFovMap) {
  mppi::Registry reg(mppi_test::build_tree_only());
  std::string err;
  auto world = reg.create_as<MapSource>("forest", PluginKind::kMapSource, &err);
  ASSERT_NE(world, nullptr) << err;
  auto map = reg.create_as<MapSource>("fov_observer", PluginKind::kMapSource, &err);
  ASSERT_NE(map, nullptr) << err;
  ParameterDeclarer dw, dm;
  world->declare_parameters(dw);
  map->declare_parameters(dm);
  ASSERT_TRUE(set_param(dw, "mode", std::string("3d")));

  mppi::MissionSpec mission;
  mission.start_position = {0, 0, 1};
  mission.goals = {{23, 38, 1.5}, {40, 23, 4}, {22, 0, 8}, {0, 22, 5}};
  InitContext wctx;
  wctx.instance = "world";
  wctx.mission = &mission;
  ASSERT_TRUE(world->init(wctx, &err)) << err;
  mppi::VoxelGrid world_grid, map_grid;
  world->initialize(world_grid);
  ASSERT_NE(world->geometry(), nullptr);
  EXPECT_EQ(world_grid.nz(), 43);
  EXPECT_EQ(world_grid.at_point(22, 38, 1.5), Cell::kOccupied);

  InitContext mctx;
  mctx.instance = "map";
  mctx.world = &world_grid;
  mctx.geometry = world->geometry();
  ASSERT_TRUE(map->init(mctx, &err)) << err;
  map->initialize(map_grid);
  EXPECT_EQ(map_grid.count(Cell::kUnknown), map_grid.cell_count());
  mppi::Reference ref;
  ref.goal.position = mission.goals[0].position;
  mppi::MapUpdateInput in;
  in.position = {20.6, 35.1, 1.5};
  in.reference = &ref;
  const auto v0 = map_grid.version();
  map->update(in, map_grid);
  EXPECT_GT(map_grid.version(), v0);
  EXPECT_EQ(map_grid.at_point(22, 38, 1.5), Cell::kOccupied);  // the cylinder ahead is seen
  EXPECT_EQ(map_grid.at_point(2, 2, 1.5), Cell::kUnknown);     // far away: still unknown

  // A goal inside a cylinder is refused by the world at init.
  auto bad = reg.create_as<MapSource>("forest", PluginKind::kMapSource, &err);
  ASSERT_NE(bad, nullptr) << err;
  ParameterDeclarer db;
  bad->declare_parameters(db);
  mission.goals[1] = {38, 22, 4};
  EXPECT_FALSE(bad->init(wctx, &err));
  EXPECT_NE(err.find("world: init failed: goal G2 (38, 22, 4) lies in occupied cell"), std::string::npos) << err;
}
