// Inflation against a brute-force reference, incremental == full, parameter
// checks; the occupancy-grid conversion feeding it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "mppi/costmap2d/inflation.hpp"
#include "mppi/costmap2d/occupancy.hpp"

using namespace mppi::costmap2d;

namespace {

CostmapGeometry geom(int nx, int ny, double res) {
  CostmapGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.resolution = res;
  g.origin_x = -1.0;
  g.origin_y = 0.5;
  return g;
}

// The documented rule, evaluated by brute force over every source.
Costmap2D brute_force(const Costmap2D& in, const InflationParams& p) {
  Costmap2D out(in.geometry(), FREE_SPACE);
  const double res = in.resolution();
  const int R = static_cast<int>(std::ceil(p.inflation_radius / res));
  for (int y = 0; y < in.ny(); ++y) {
    for (int x = 0; x < in.nx(); ++x) {
      double best = 1e300;
      for (int sy = 0; sy < in.ny(); ++sy)
        for (int sx = 0; sx < in.nx(); ++sx) {
          const std::uint8_t v = in.at(sx, sy);
          if (v == LETHAL_OBSTACLE || (p.inflate_around_unknown && v == NO_INFORMATION))
            best = std::min(best, std::sqrt(double(sx - x) * (sx - x) + double(sy - y) * (sy - y)));
        }
      std::uint8_t c = FREE_SPACE;
      if (best <= R) {
        if (best == 0) c = LETHAL_OBSTACLE;
        else if (best * res <= p.inscribed_radius) c = INSCRIBED_INFLATED_OBSTACLE;
        else c = static_cast<std::uint8_t>(252 * std::exp(-p.cost_scaling_factor * (best * res - p.inscribed_radius)));
      }
      const std::uint8_t v = in.at(x, y);
      std::uint8_t r;
      if (v == NO_INFORMATION) r = (p.inflate_unknown ? c > 0 : c >= 253) ? c : v;
      else r = std::max(v, c);
      out.set(x, y, r);
    }
  }
  return out;
}

void random_map(Costmap2D* m, std::mt19937& rng, double p_lethal, double p_unknown) {
  std::uniform_real_distribution<double> u(0, 1);
  for (int y = 0; y < m->ny(); ++y)
    for (int x = 0; x < m->nx(); ++x) {
      const double r = u(rng);
      std::uint8_t v = FREE_SPACE;
      if (r < p_lethal) v = LETHAL_OBSTACLE;
      else if (r < p_lethal + p_unknown) v = NO_INFORMATION;
      else if (r < p_lethal + p_unknown + 0.05) v = static_cast<std::uint8_t>(rng() % 253);
      m->set(x, y, v);
    }
}

void expect_same(const Costmap2D& a, const Costmap2D& b, const char* what) {
  ASSERT_EQ(a.geometry(), b.geometry());
  int bad = 0;
  for (int y = 0; y < a.ny(); ++y)
    for (int x = 0; x < a.nx(); ++x)
      if (a.at(x, y) != b.at(x, y) && ++bad < 5)
        ADD_FAILURE() << what << ": cell (" << x << ", " << y << ") " << int(a.at(x, y)) << " vs "
                      << int(b.at(x, y));
  EXPECT_EQ(bad, 0) << what;
}

}  // namespace

TEST(Inflation, Nav2CostFormula) {
  InflationParams p;
  p.inflation_radius = 1.0;
  p.cost_scaling_factor = 2.0;
  p.inscribed_radius = 0.25;
  const double res = 0.25;
  EXPECT_EQ(inflation_cost(0, res, p), LETHAL_OBSTACLE);
  EXPECT_EQ(inflation_cost(1, res, p), INSCRIBED_INFLATED_OBSTACLE);  // 0.25 <= 0.25
  // 2 cells = 0.5 m: 252 * exp(-2 * 0.25) = 152.84 -> 152 (truncated).
  EXPECT_EQ(inflation_cost(2, res, p), 152);
  // sqrt(5) cells: 252 * exp(-2 * (0.559 - 0.25)) = 135.8 -> 135.
  EXPECT_EQ(inflation_cost(std::sqrt(5.0), res, p), 135);

  // One lethal cell in the middle: the cells at 4 cells (1 m) are inflated,
  // those just beyond are not (cell radius ceil(1.0 / 0.25) = 4).
  Costmap2D in(geom(21, 21, res), FREE_SPACE);
  in.set(10, 10, LETHAL_OBSTACLE);
  InflationLayer layer(p);
  Costmap2D out;
  layer.inflate(in, &out);
  EXPECT_EQ(layer.cell_inflation_radius(), 4);
  EXPECT_EQ(out.at(10, 10), LETHAL_OBSTACLE);
  EXPECT_EQ(out.at(11, 10), INSCRIBED_INFLATED_OBSTACLE);
  EXPECT_EQ(out.at(12, 10), 152);
  EXPECT_EQ(out.at(12, 11), 135);
  EXPECT_EQ(out.at(14, 10), static_cast<std::uint8_t>(252 * std::exp(-2.0 * 0.75)));
  EXPECT_EQ(out.at(15, 10), FREE_SPACE);
  EXPECT_EQ(out.at(13, 13), FREE_SPACE);  // sqrt(18) > 4
  EXPECT_TRUE(out.all_dirty());
}

TEST(Inflation, MatchesBruteForce) {
  std::mt19937 rng(7);
  struct Case {
    double res, infl, csf, insc;
    bool unknown, around;
  } cases[] = {
      {0.05, 0.55, 10.0, 0.2, false, false}, {0.1, 0.35, 3.0, 0.0, true, false},
      {0.2, 1.0, 1.0, 0.3, false, true},     {0.5, 0.0, 10.0, 0.0, false, false},
      {0.05, 0.22, 0.0, 0.22, true, true},
  };
  for (const Case& c : cases) {
    Costmap2D in(geom(37, 29, c.res), FREE_SPACE);
    random_map(&in, rng, 0.03, 0.05);
    InflationParams p;
    p.inflation_radius = c.infl;
    p.cost_scaling_factor = c.csf;
    p.inscribed_radius = c.insc;
    p.inflate_unknown = c.unknown;
    p.inflate_around_unknown = c.around;
    InflationLayer layer(p);
    Costmap2D out;
    layer.inflate(in, &out);
    expect_same(out, brute_force(in, p), "brute force");
  }
  // Empty and full maps.
  InflationParams p;
  InflationLayer layer(p);
  Costmap2D in(geom(9, 7, 0.05), FREE_SPACE), out;
  layer.inflate(in, &out);
  EXPECT_EQ(out.count(FREE_SPACE), 63u);
  in.fill(in.full_window(), LETHAL_OBSTACLE);
  layer.inflate(in, &out);
  EXPECT_EQ(out.count(LETHAL_OBSTACLE), 63u);
}

TEST(Inflation, IncrementalEqualsFull) {
  std::mt19937 rng(12345);
  for (int variant = 0; variant < 3; ++variant) {
    InflationParams p;
    p.inflation_radius = variant == 0 ? 0.55 : variant == 1 ? 0.3 : 0.8;
    p.inscribed_radius = variant == 2 ? 0.25 : 0.1;
    p.cost_scaling_factor = 4.0;
    p.inflate_unknown = variant == 1;
    p.inflate_around_unknown = variant == 2;
    Costmap2D in(geom(80, 60, 0.05), FREE_SPACE);
    random_map(&in, rng, 0.01, 0.03);
    InflationLayer layer(p), ref_layer(p);
    Costmap2D out, ref;
    layer.inflate(in, &out);
    in.clear_changes();
    for (int step = 0; step < 40; ++step) {
      const int kinds = static_cast<int>(rng() % 4);
      for (int k = 0; k <= kinds; ++k) {
        const int x = static_cast<int>(rng() % 80), y = static_cast<int>(rng() % 60);
        const std::uint8_t vals[] = {FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION, 100};
        const std::uint8_t v = vals[rng() % 4];
        if (rng() % 2) in.set(x, y, v);
        else in.fill({x, y, x + 1 + static_cast<int>(rng() % 6), y + 1 + static_cast<int>(rng() % 4)}, v);
      }
      // What changes in the output lies in the recorded windows.
      Costmap2D before;
      before.copy_from(out);
      out.clear_changes();
      layer.update(in, in.dirty_windows(), &out);
      const Window b = out.dirty_bounds();
      for (int y = 0; y < out.ny(); ++y)
        for (int x = 0; x < out.nx(); ++x) {
          if (out.at(x, y) != before.at(x, y)) {
            ASSERT_TRUE(x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1) << x << "," << y;
          }
        }
      in.clear_changes();
      ref_layer.inflate(in, &ref);
      expect_same(out, ref, "incremental");
      if (HasFailure()) {
        ADD_FAILURE() << "variant " << variant << " step " << step;
        return;
      }
    }
  }
}

TEST(Inflation, UpdateTouchesOnlyTheGrownWindow) {
  InflationParams p;
  p.inflation_radius = 0.5;  // 5 cells at 0.1
  p.inscribed_radius = 0.1;
  Costmap2D in(geom(50, 50, 0.1), FREE_SPACE);
  InflationLayer layer(p);
  Costmap2D out;
  layer.inflate(in, &out);
  in.clear_changes();
  out.clear_changes();
  in.set(20, 30, LETHAL_OBSTACLE);
  // Poison a cell far away: update() must not rewrite it.
  out.mutable_data()[out.index(2, 2)] = 77;
  layer.update(in, in.dirty_windows(), &out);
  ASSERT_EQ(out.dirty_windows().size(), 1u);
  EXPECT_EQ(out.dirty_windows()[0], (Window{15, 25, 26, 36}));
  EXPECT_EQ(out.at(2, 2), 77);
  EXPECT_EQ(out.at(20, 30), LETHAL_OBSTACLE);
  EXPECT_EQ(out.at(21, 30), INSCRIBED_INFLATED_OBSTACLE);
  EXPECT_GT(out.at(25, 30), 0);
}

TEST(Inflation, ParameterValidation) {
  std::string err;
  InflationParams p;
  EXPECT_TRUE(p.validate(&err));
  p.inflation_radius = -1;
  EXPECT_FALSE(p.validate(&err));
  EXPECT_NE(err.find("inflation_radius -1"), std::string::npos) << err;
  p.inflation_radius = 0.5;
  p.cost_scaling_factor = std::nan("");
  EXPECT_FALSE(p.validate(&err));
  EXPECT_NE(err.find("cost_scaling_factor"), std::string::npos) << err;
  p.cost_scaling_factor = 1;
  p.inscribed_radius = 0.6;
  EXPECT_FALSE(p.validate(&err));
  EXPECT_NE(err.find("inscribed_radius 0.6 m exceeds inflation_radius 0.5"), std::string::npos) << err;
  EXPECT_THROW(InflationLayer{p}, std::invalid_argument);
  p.inscribed_radius = 0.1;
  p.inflation_radius = 100.0;
  EXPECT_FALSE(p.validate(&err, 0.001));
  EXPECT_NE(err.find("cells"), std::string::npos) << err;
}

TEST(Occupancy, VoxelGridToCostmapWithPolicies) {
  mppi::GridGeometry g;
  g.size = {6, 4, 1};
  g.resolution = {0.5, 0.5, 1.0};
  g.origin = {-1.0, 2.0, 0.0};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  grid.set(1, 2, 0, mppi::Cell::kOccupied);
  grid.set(4, 0, 0, mppi::Cell::kUnknown);
  grid.set_outside(mppi::Cell::kUnknown);
  for (auto pol : {UnknownPolicy::kFree, UnknownPolicy::kUnknown, UnknownPolicy::kLethal}) {
    OccupancyConverter conv({pol});
    Costmap2D m;
    std::string err;
    ASSERT_TRUE(conv.rebuild(grid, &m, &err)) << err;
    EXPECT_EQ(m.nx(), 6);
    EXPECT_EQ(m.ny(), 4);
    EXPECT_DOUBLE_EQ(m.resolution(), 0.5);
    EXPECT_DOUBLE_EQ(m.origin_x(), -1.0);
    EXPECT_DOUBLE_EQ(m.origin_y(), 2.0);
    EXPECT_EQ(m.at(1, 2), LETHAL_OBSTACLE);
    EXPECT_EQ(m.at(0, 0), FREE_SPACE);
    const std::uint8_t u = occupancy_to_cost(mppi::Cell::kUnknown, pol);
    EXPECT_EQ(u, pol == UnknownPolicy::kFree ? FREE_SPACE
                 : pol == UnknownPolicy::kLethal ? LETHAL_OBSTACLE : NO_INFORMATION);
    EXPECT_EQ(m.at(4, 0), u);
    EXPECT_EQ(m.outside(), u);
  }
  UnknownPolicy pol;
  EXPECT_TRUE(parse_unknown_policy("lethal", &pol));
  EXPECT_EQ(pol, UnknownPolicy::kLethal);
  EXPECT_FALSE(parse_unknown_policy("Lethal", &pol));
}

TEST(Occupancy, ErrorsAreOneLine) {
  mppi::GridGeometry g;
  g.size = {6, 4, 2};
  g.resolution = {0.5, 0.5, 1.0};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  OccupancyConverter conv;
  Costmap2D m;
  std::string err;
  EXPECT_FALSE(conv.refresh(grid, &m, &err));
  EXPECT_NE(err.find("nz == 1"), std::string::npos) << err;
  g.size = {6, 4, 1};
  g.resolution = {0.5, 0.25, 1.0};
  grid.reset(g, mppi::Cell::kFree);
  EXPECT_FALSE(conv.refresh(grid, &m, &err));
  EXPECT_NE(err.find("square cells"), std::string::npos) << err;
  EXPECT_EQ(m.cell_count(), 0u);
}

TEST(Occupancy, IncrementalRefreshThenInflationEqualsFull) {
  mppi::GridGeometry g;
  g.size = {70, 50, 1};
  g.resolution = {0.1, 0.1, 1.0};
  g.origin = {0.0, 0.0, 0.0};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  std::mt19937 rng(99);
  for (int i = 0; i < 120; ++i)
    grid.set(static_cast<int>(rng() % 70), static_cast<int>(rng() % 50), 0,
             i % 3 ? mppi::Cell::kOccupied : mppi::Cell::kUnknown);
  OccupancyConverter conv({UnknownPolicy::kUnknown});
  InflationParams p;
  p.inflation_radius = 0.4;
  p.inscribed_radius = 0.15;
  p.cost_scaling_factor = 5.0;
  InflationLayer layer(p);
  Costmap2D occ, infl;
  std::string err;
  ASSERT_TRUE(conv.refresh(grid, &occ, &err)) << err;
  EXPECT_TRUE(occ.all_dirty());
  layer.update(occ, &infl);  // all dirty: a full inflation
  EXPECT_TRUE(infl.all_dirty());
  grid.clear_changes();
  occ.clear_changes();
  for (int step = 0; step < 25; ++step) {
    const int n = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < n; ++i) {
      const mppi::Cell cs[] = {mppi::Cell::kFree, mppi::Cell::kOccupied, mppi::Cell::kUnknown};
      grid.set(static_cast<int>(rng() % 70), static_cast<int>(rng() % 50), 0, cs[rng() % 3]);
    }
    ASSERT_TRUE(conv.refresh(grid, &occ, &err)) << err;
    EXPECT_FALSE(occ.all_dirty());  // incremental
    infl.clear_changes();
    layer.update(occ, &infl);
    EXPECT_FALSE(infl.all_dirty());
    grid.clear_changes();
    occ.clear_changes();
    Costmap2D full_occ, full_infl;
    OccupancyConverter fresh({UnknownPolicy::kUnknown});
    ASSERT_TRUE(fresh.rebuild(grid, &full_occ, &err));
    expect_same(occ, full_occ, "occupancy");
    InflationLayer fresh_layer(p);
    fresh_layer.inflate(full_occ, &full_infl);
    expect_same(infl, full_infl, "inflation");
    if (HasFailure()) return;
  }
}

// The mirror finds changes by comparison whoever cleared the grid's change
// list: per changed row it reports the span from the first to the last
// changed cell, windows covering them, and nothing when only the version
// moved back to equal cells.
TEST(OccupancyMirror, ReportsEveryChangedRowSpanWhateverClearedTheChangeList) {
  mppi::GridGeometry g;
  g.size = {40, 30, 1};
  g.resolution = {0.1, 0.1, 1.0};
  mppi::VoxelGrid grid(g, mppi::Cell::kUnknown);
  std::mt19937 rng(7);
  OccupancyMirror mirror;
  mirror.reset(grid, 4);
  std::vector<std::int8_t> before(grid.data(), grid.data() + grid.cell_count());
  for (int step = 0; step < 30; ++step) {
    const int n = 1 + static_cast<int>(rng() % 12);
    for (int i = 0; i < n; ++i) {
      const mppi::Cell cs[] = {mppi::Cell::kFree, mppi::Cell::kOccupied, mppi::Cell::kUnknown};
      grid.set(static_cast<int>(rng() % 40), static_cast<int>(rng() % 30), 0, cs[rng() % 3]);
    }
    grid.clear_changes();  // as the core's device upload does
    std::vector<std::size_t> seen;
    const std::vector<Window>& w = mirror.sync(grid, [&](std::size_t i) { seen.push_back(i); });
    std::vector<std::size_t> changed, expected;  // changed cells; the spans of their rows
    for (std::size_t i = 0; i < grid.cell_count(); ++i)
      if (grid.data()[i] != before[i]) changed.push_back(i);
    for (std::size_t k = 0; k < changed.size();) {
      std::size_t last = k;
      while (last + 1 < changed.size() && changed[last + 1] / 40 == changed[k] / 40) ++last;
      for (std::size_t i = changed[k]; i <= changed[last]; ++i) expected.push_back(i);
      k = last + 1;
    }
    EXPECT_EQ(seen, expected) << "step " << step;
    EXPECT_LE(w.size(), 4u);
    EXPECT_EQ(w.empty(), changed.empty());
    for (std::size_t i : changed) {
      const int ix = static_cast<int>(i % 40), iy = static_cast<int>(i / 40);
      EXPECT_TRUE(std::any_of(w.begin(), w.end(), [&](const Window& r) {
        return ix >= r.x0 && ix < r.x1 && iy >= r.y0 && iy < r.y1;
      })) << "cell " << ix << "," << iy << " outside every window at step " << step;
    }
    EXPECT_TRUE(std::equal(mirror.cells().begin(), mirror.cells().end(), grid.data()));
    before.assign(grid.data(), grid.data() + grid.cell_count());
  }
  // A write back to the same value moves the version but changes nothing.
  const mppi::Cell c = static_cast<mppi::Cell>(grid.data()[0]);
  grid.set(0, 0, 0, c == mppi::Cell::kFree ? mppi::Cell::kOccupied : mppi::Cell::kFree);
  grid.set(0, 0, 0, c);
  int calls = 0;
  EXPECT_TRUE(mirror.sync(grid, [&](std::size_t) { ++calls; }).empty());
  EXPECT_EQ(calls, 0);
}
