// mppi_maps_bench: timings of the map code (not a test; run by hand).
//   build-<you>/bin/mppi_maps_bench
#include <chrono>
#include <cstdio>
#include "basic.hpp"
#include "forest.hpp"
using namespace mppi;
using clk = std::chrono::steady_clock;
static double ms(clk::time_point a) { return std::chrono::duration<double, std::milli>(clk::now() - a).count(); }
int main() {
  maps::ForestSource f; ParameterDeclarer d; f.declare_parameters(d);
  d.find("mode")->assign(ParamValue(std::string("3d")));
  InitContext c; c.instance = "world"; std::string e;
  auto t = clk::now();
  for (int i = 0; i < 20; ++i) { maps::ForestSource g; ParameterDeclarer dd; g.declare_parameters(dd); dd.find("mode")->assign(ParamValue(std::string("3d"))); g.init(c, &e); }
  std::printf("forest 3d build (122 cylinders, 43x43x43): %.3f ms\n", ms(t) / 20);
  f.init(c, &e);
  VoxelGrid w; f.initialize(w);
  maps::FovObserverSource o; ParameterDeclarer dm; o.declare_parameters(dm);
  InitContext mc; mc.world = &w; mc.instance = "map"; if (!o.init(mc, &e)) { std::puts(e.c_str()); return 1; }
  VoxelGrid m; o.initialize(m);
  Reference ref; ref.goal.position = {23, 38, 1.5};
  MapUpdateInput in; in.reference = &ref;
  const int N = 20000; t = clk::now();
  for (int k = 0; k < N; ++k) { double s = (k % 1000) / 1000.0; in.position = {s * 23, s * 38, 0.2 + 1.3 * s}; m.clear_changes(); o.update(in, m); }
  std::printf("fov_observer update (5x5x3 m = 5x5x15 cells): %.2f us\n", ms(t) * 1000 / N);
  double dsum = 0; t = clk::now();
  for (int k = 0; k < N; ++k) { double p[3] = {k % 40 * 1.0, k % 37 * 1.0, 1.0 + k % 7}; dsum += f.world().distance(p); }
  std::printf("forest exact distance (122 cylinders): %.2f us (%g)\n", ms(t) * 1000 / N, dsum);
  t = clk::now(); w.save("mppi_maps_bench.mppigrid", &e); std::printf("save 79507 cells: %.2f ms\n", ms(t));
  VoxelGrid l; t = clk::now(); VoxelGrid::load("mppi_maps_bench.mppigrid", &l, &e); std::printf("load: %.2f ms\n", ms(t));
  std::remove("mppi_maps_bench.mppigrid");
}
