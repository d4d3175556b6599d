// The `quadrotor_navigation` cost plugin (see quadrotor_navigation.hpp).
//
// Hot path layout: per step t and chunk of kChunk lanes,
//  1. the goal term over the non-zero entries of Q, one vectorised loop each
//     (the yaw error is wrapped with a floor written as truncation so that the
//     loop stays vectorisable with SSE2);
//  2. a vectorised loop for C2 (|cos a| < m tested as |a mod pi| > acos m, no
//     cosine needed) and the ground part of C1;
//  3. a scalar, branch-light loop for the voxel lookups (a gather).
// Lane loops use std::min/max/copysign, never std::fmin/fmax (they block GCC's
// vectoriser). Check with -fopt-info-vec-optimized.
#include "quadrotor_navigation.hpp"

#include <algorithm>
#include <cmath>


#include "mppi/dynamics.hpp"

namespace mppi {
namespace plugins {

// Lane loops are compiled for baseline x86-64 and for AVX2 and picked at load
// time (GCC function multi-versioning): portable binaries, 8-wide vectors
// where available, bit-identical results (no FMA in either clone,
// -ffp-contract=off under ISO C++).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(MPPI_NO_CLONES)
#define MPPI_NAV_CLONES __attribute__((noinline, target_clones("avx2", "default")))
#else
#define MPPI_NAV_CLONES __attribute__((noinline))
#endif

namespace {
constexpr float kPi = 3.14159265358979323846f;

// acc[k] += q * (a[k] - des)^2 over n lanes (acc[k] = ... when first).
MPPI_NAV_CLONES void add_sq(int n, bool first, float q, float des, const float* __restrict a,
            float* __restrict acc) {
  if (first) {
    for (int k = 0; k < n; ++k) {
      const float d = a[k] - des;
      acc[k] = 0.f + q * d * d;
    }
    return;
  }
  for (int k = 0; k < n; ++k) {
    const float d = a[k] - des;
    acc[k] += q * d * d;
  }
}

// Same with the difference wrapped to [-pi, pi] (quad::wrap_angle_fast).
MPPI_NAV_CLONES void add_sq_wrapped(int n, bool first, float q, float des, const float* __restrict a,
                                    float* __restrict acc) {
  for (int k = 0; k < n; ++k) {
    const float d = quad::wrap_angle_fast(a[k] - des);
    acc[k] = (first ? 0.f : acc[k]) + q * d * d;
  }
}

// acc[k] = quad::nav_position_tail(acc[k], lin_sq) (lin_sq > 0).
MPPI_NAV_CLONES void position_tail_lanes(int n, float lin_sq, float* __restrict acc) {
  for (int k = 0; k < n; ++k) {
    const float p = acc[k];
    const float lin = 2.f * std::sqrt(std::max(p, 0.f) * lin_sq) - lin_sq;
    acc[k] = p > lin_sq ? lin : p;
  }
}

// part[k] = goal + w_limits * C2, ground[k] = (z < ground), bad[k] = non-finite goal.
struct LimitConsts {
  float v_max_sq, acos_min_cos, ceiling, ground, w_limits, w_collision, collision_speed_inv_sq;
};
MPPI_NAV_CLONES void limits_lanes(int n, const LimitConsts c, const float* __restrict acc,
                  const float* __restrict z, const float* __restrict vx,
                  const float* __restrict vy, const float* __restrict vz,
                  const float* __restrict phi, const float* __restrict theta,
                  float* __restrict part, float* __restrict ground, float* __restrict bad,
                  float* __restrict cw) {
  for (int k = 0; k < n; ++k) {
    const float v2 = vx[k] * vx[k] + vy[k] * vy[k] + vz[k] * vz[k];
    cw[k] = c.w_collision * (1.f + v2 * c.collision_speed_inv_sq);
    // Flags as 0/1 floats combined with max: keeps the loop if-convertible.
    const float f_speed = v2 > c.v_max_sq ? 1.f : 0.f;
    const float f_phi = quad::cos_abs_below(phi[k], c.acos_min_cos) ? 1.f : 0.f;
    const float f_theta = quad::cos_abs_below(theta[k], c.acos_min_cos) ? 1.f : 0.f;
    const float f_ceil = z[k] > c.ceiling ? 1.f : 0.f;
    const float c2 = std::max(std::max(f_speed, f_phi), std::max(f_theta, f_ceil));
    const float g = acc[k];
    const float finite = std::fabs(g) <= 3.4e38f ? 1.f : 0.f;  // false for NaN and inf
    const float ok = g + c2 * c.w_limits;
    part[k] = finite != 0.f ? ok : c.w_collision + c.w_limits;
    bad[k] = 1.f - finite;
    ground[k] = z[k] < c.ground ? 1.f : 0.f;
  }
}

// Cell lookups of n points (same arithmetic as VoxelGrid::at_point, but the
// bounds are checked in float before any int conversion, so infinite or huge
// coordinates are simply outside). idx[k] = linear index, or -1 if outside.
struct GridConsts {
  float ox, oy, oz, irx, iry, irz, fnx, fny, fnz;
  int nx, ny;
};
MPPI_NAV_CLONES void grid_index_lanes(int n, const GridConsts g, float dx, float dy, float dz,
                      const float* __restrict px, const float* __restrict py,
                      const float* __restrict pz, int* __restrict idx) {
  for (int k = 0; k < n; ++k) {
    const float fx = (px[k] + dx - g.ox) * g.irx;
    const float fy = (py[k] + dy - g.oy) * g.iry;
    const float fz = (pz[k] + dz - g.oz) * g.irz;
    const bool in = (fx >= 0.f) & (fy >= 0.f) & (fz >= 0.f) & (fx < g.fnx) & (fy < g.fny) &
                    (fz < g.fnz);
    const int ix = static_cast<int>(in ? fx : 0.f), iy = static_cast<int>(in ? fy : 0.f),
              iz = static_cast<int>(in ? fz : 0.f);
    const int li = (iz * g.ny + iy) * g.nx + ix;
    idx[k] = in ? li : -1;
  }
}

// out[k] = part + cw * max(ground, col) + pen (part alone for a bad state).
MPPI_NAV_CLONES void combine_lanes(int n, const float* __restrict cw, const float* __restrict part,
                                   const float* __restrict ground, const float* __restrict col,
                                   const float* __restrict pen, const float* __restrict bad,
                                   float* __restrict o) {
  for (int k = 0; k < n; ++k) {
    const float c1 = std::max(ground[k], col[k]);
    const float v = (part[k] + cw[k] * c1) + pen[k];
    o[k] = bad[k] != 0.f ? part[k] : v;
  }
}

// o[k] += w * share[k] (the clearance term).
MPPI_NAV_CLONES void add_clearance_lanes(int n, float w, const float* __restrict share, float* __restrict o) {
  for (int k = 0; k < n; ++k) o[k] = o[k] + w * share[k];
}

int cell_slot(Cell c) { return static_cast<int>(c) + 1; }  // -1,0,1 -> 0,1,2
}  // namespace

void QuadrotorNavigationCost::on_declare_parameters(ParameterDeclarer& p) {
  p.add("q_slow", &q_slow_, std::vector<double>{2.5, 2.5, 5, 1, 1, 50, 0, 0, 0, 0, 0, 0})
      .size(12).at_least(0.0).dynamic()
      .describe("diagonal of Q over [x y z phi theta psi vx vy vz p q r] when v_max <= speed_switch");
  p.add("q_fast", &q_fast_, std::vector<double>{5, 5, 15, 30, 30, 50, 0, 0, 0, 0, 0, 0})
      .size(12).at_least(0.0).dynamic()
      .describe("diagonal of Q when v_max > speed_switch");
  p.add("speed_switch", &speed_switch_, 1.5).positive().unit("m/s").dynamic()
      .describe("Reference::speed_limit at or below which q_slow applies");
  p.add("w_collision", &w_collision_, 1e8).at_least(0.0).dynamic()
      .describe("weight of C1 (ground or occupied voxel)");
  p.add("w_limits", &w_limits_, 1e5).at_least(0.0).dynamic()
      .describe("weight of C2 (speed above v_max, |cos phi| or |cos theta| small, above the ceiling)");
  p.add("ground_height", &ground_height_, 0.0).unit("m").describe("C1: z below this collides");
  p.add("ground_clearance", &ground_clearance_, 0.0).at_least(0.0).unit("m").dynamic()
      .describe("C1 also below ground_height + this, except while landing (the vehicle's radius "
                "plus a margin keeps the rollouts' centres clear of the ground; the paper: 0)");
  p.add("ceiling", &ceiling_, 8.5).unit("m").describe("C2: z above this violates the limits");
  p.add("min_cos_attitude", &min_cos_, 0.1).range(0.0, 1.0)
      .describe("C2: |cos phi| or |cos theta| below this violates the limits");
  p.add("unknown_policy", &unknown_policy_, std::string("free"))
      .choices({"free", "occupied", "penalty"})
      .describe("how unknown map cells (-1) count: free, occupied (C1) or unknown_penalty");
  p.add("unknown_penalty", &unknown_penalty_, 1e4).at_least(0.0).dynamic()
      .describe("cost added per step in an unknown cell when unknown_policy = penalty");
  p.add("collision_radius", &collision_radius_, 0.0).at_least(0.0).unit("m")
      .describe("0: look up the map at the centre only (the world source inflates obstacles); "
                "> 0: also at +-radius along x, y, z");
  p.add("collision_speed", &collision_speed_, 0.0).at_least(0.0).unit("m/s").dynamic()
      .describe("0: C1 costs w_collision per step (the paper); v_c > 0: w_collision * (1 + |v|^2 / v_c^2), so that "
                "a rollout that cannot avoid a collision does not cross the obstacle fast to spend fewer steps in it "
                "(the least costly crossing is at v_c)");
  p.add("clearance_radius", &clearance_radius_, 0.0).at_least(0.0).unit("m")
      .describe("0: no clearance term; > 0: the map is also looked up at 10 points at this distance "
                "around the position (8 horizontal directions, up, down), and w_clearance times the "
                "share of them in cells that count as occupied is added (keeps rollouts off obstacles)");
  p.add("w_clearance", &w_clearance_, 0.0).at_least(0.0).dynamic()
      .describe("weight of the clearance term per step (all 10 points occupied), see clearance_radius");
  p.add("goal_linear_beyond", &goal_linear_beyond_, 0.0).at_least(0.0).unit("m").dynamic()
      .describe("0: the paper's quadratic goal term; D > 0: its horizontal part q_x e_x^2 + q_y e_y^2 "
                "turns linear beyond q_x D^2 (pseudo-Huber), so that the spread of the "
                "rollout costs no longer grows with the distance to the goal");
  p.add("terminal_weight", &terminal_weight_, 0.0).at_least(0.0)
      .describe("terminal cost = terminal_weight * goal term of x_T (the paper: 0)");
}

bool QuadrotorNavigationCost::on_validate(std::string* error) const {
  if (!(ceiling_ > ground_height_)) {
    *error = "ceiling (" + std::to_string(ceiling_) + " m) must be above ground_height (" +
             std::to_string(ground_height_) + " m)";
    return false;
  }
  if (q_slow_.size() != 12 || q_fast_.size() != 12) {
    *error = "q_slow and q_fast must have 12 entries (one per state element)";
    return false;
  }
  return true;
}

void QuadrotorNavigationCost::on_init(const InitContext& ctx) {
  if (ctx.dynamics) {
    static const char* kNames[] = {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz"};
    const VectorSpec& s = ctx.dynamics->state_spec();
    if (s.size() != 12)
      throw PluginError("quadrotor_navigation needs the 12-state quadrotor model; the dynamics has " +
                        std::to_string(s.size()) + " states (use dynamics plugin 'quadrotor')");
    for (int i = 0; i < 9; ++i)
      if (s.elements[i].name != kNames[i])
        throw PluginError("quadrotor_navigation expects state element " + std::to_string(i) +
                          " to be '" + kNames[i] + "' but the dynamics calls it '" +
                          s.elements[i].name + "' (use dynamics plugin 'quadrotor')");
  }
  map_ = ctx.map;
  landing_index_ = ctx.reference_extension("landing");
  apply_options();
  rebuild();
}

bool QuadrotorNavigationCost::on_parameter_changed(const std::string&, std::string* error) {
  if (!on_validate(error)) return false;
  apply_options();
  rebuild();
  return true;
}

void QuadrotorNavigationCost::apply_options() {
  unknown_ = unknown_policy_ == "occupied" ? UnknownPolicy::kOccupied
           : unknown_policy_ == "penalty"  ? UnknownPolicy::kPenalty : UnknownPolicy::kFree;
}

void QuadrotorNavigationCost::rebuild() {
  const bool slow = reference_.speed_limit <= speed_switch_;
  const std::vector<double>& q = slow ? q_slow_ : q_fast_;
  n_active_ = 0;
  for (int i = 0; i < quad::kStateDim; ++i) {
    nav_.q[i] = i < static_cast<int>(q.size()) ? static_cast<float>(q[i]) : 0.f;
    nav_.x_des[i] = 0.f;
    if (nav_.q[i] != 0.f) active_[n_active_++] = i;
  }
  nav_.x_des[quad::kX] = static_cast<float>(reference_.goal.position[0]);
  nav_.x_des[quad::kY] = static_cast<float>(reference_.goal.position[1]);
  nav_.x_des[quad::kZ] = static_cast<float>(reference_.goal.position[2]);
  nav_.x_des[quad::kPsi] = static_cast<float>(reference_.goal.yaw());
  nav_.pos_linear_sq = static_cast<float>(nav_.q[quad::kX] * goal_linear_beyond_ * goal_linear_beyond_);
  nav_.w_collision = static_cast<float>(w_collision_);
  nav_.collision_speed_inv_sq =
      collision_speed_ > 0.0 ? static_cast<float>(1.0 / (collision_speed_ * collision_speed_)) : 0.f;
  nav_.w_clearance = clearance_radius_ > 0.0 ? static_cast<float>(w_clearance_) : 0.f;
  nav_.w_limits = static_cast<float>(w_limits_);
  nav_.ground_height = static_cast<float>(ground_height_ + (landing() ? 0.0 : ground_clearance_));
  nav_.ceiling = static_cast<float>(ceiling_);
  const double vmax = reference_.speed_limit;
  nav_.v_max_sq = static_cast<float>(vmax * vmax);
  nav_.min_cos = static_cast<float>(min_cos_);
  nav_.acos_min_cos = static_cast<float>(std::acos(min_cos_));
  const int u = cell_slot(Cell::kUnknown), f = cell_slot(Cell::kFree), o = cell_slot(Cell::kOccupied);
  nav_.cell_collides[f] = 0.f;
  nav_.cell_collides[o] = 1.f;
  nav_.cell_collides[u] = unknown_ == UnknownPolicy::kOccupied ? 1.f : 0.f;
  nav_.cell_penalty[f] = nav_.cell_penalty[o] = 0.f;
  nav_.cell_penalty[u] = unknown_ == UnknownPolicy::kPenalty ? static_cast<float>(unknown_penalty_) : 0.f;
}

void QuadrotorNavigationCost::set_reference(const Reference& ref) {
  Cost::set_reference(ref);
  rebuild();  // fixed-size arrays only: no allocation
}

void QuadrotorNavigationCost::running_cost(const BatchView<const float>& x,
                                           const BatchView<const float>&, float* out,
                                           int stride) const {
  alignas(32) float acc[kChunk], part[kChunk], ground[kChunk], bad[kChunk], col[kChunk],
      pen[kChunk], share[kChunk], cw[kChunk];
  alignas(32) int idx[kChunk];
  const LimitConsts lc{nav_.v_max_sq, nav_.acos_min_cos, nav_.ceiling, nav_.ground_height,
                       nav_.w_limits, nav_.w_collision, nav_.collision_speed_inv_sq};
  for (int t = 0; t < x.steps; ++t) {
    float* out_t = out + static_cast<std::ptrdiff_t>(t) * stride;
    for (int l0 = 0; l0 < x.lanes; l0 += kChunk) {
      const int n = std::min(kChunk, x.lanes - l0);
      auto X = [&](int i) { return x.at(t, i) + l0; };
      bool first = true;
      int a = 0;
      for (; a < n_active_ && active_[a] <= quad::kY; ++a, first = false)
        add_sq(n, first, nav_.q[active_[a]], nav_.x_des[active_[a]], X(active_[a]), acc);
      if (nav_.pos_linear_sq > 0.f) {
        if (first) std::fill(acc, acc + n, 0.f);
        first = false;
        position_tail_lanes(n, nav_.pos_linear_sq, acc);
      }
      for (; a < n_active_; ++a, first = false) {
        const int i = active_[a];
        if (i == quad::kPsi)
          add_sq_wrapped(n, first, nav_.q[i], nav_.x_des[i], X(i), acc);
        else
          add_sq(n, first, nav_.q[i], nav_.x_des[i], X(i), acc);
      }
      if (first) std::fill(acc, acc + n, 0.f);
      limits_lanes(n, lc, acc, X(quad::kZ), X(quad::kVx), X(quad::kVy), X(quad::kVz),
                   X(quad::kPhi), X(quad::kTheta), part, ground, bad, cw);
      float* o = out_t + l0;
      if (!map_) {
        for (int k = 0; k < n; ++k) {
          const float s = part[k] + cw[k] * ground[k];
          o[k] = bad[k] != 0.f ? part[k] : s;
        }
        continue;
      }
      // Map terms: index computation vectorised, then the gather.
      const GridGeometry& geo = map_->geometry();
      GridConsts gc;
      gc.ox = static_cast<float>(geo.origin[0]);
      gc.oy = static_cast<float>(geo.origin[1]);
      gc.oz = static_cast<float>(geo.origin[2]);
      gc.irx = static_cast<float>(1.0 / geo.resolution[0]);
      gc.iry = static_cast<float>(1.0 / geo.resolution[1]);
      gc.irz = static_cast<float>(1.0 / geo.resolution[2]);
      gc.fnx = static_cast<float>(geo.size[0]);
      gc.fny = static_cast<float>(geo.size[1]);
      gc.fnz = static_cast<float>(geo.size[2]);
      gc.nx = geo.size[0];
      gc.ny = geo.size[1];
      const std::int8_t* cells = map_->data();
      const int out_slot = cell_slot(map_->outside());
      const float* tab_c = nav_.cell_collides;
      const float* tab_p = nav_.cell_penalty;
      const float r = static_cast<float>(collision_radius_);
      const int n_pts = r > 0.f ? 7 : 1;
      const float off[7][3] = {{0, 0, 0}, {r, 0, 0}, {-r, 0, 0}, {0, r, 0},
                               {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
      for (int s = 0; s < n_pts; ++s) {
        grid_index_lanes(n, gc, off[s][0], off[s][1], off[s][2], X(quad::kX), X(quad::kY),
                         X(quad::kZ), idx);
        for (int k = 0; k < n; ++k) {
          const int i = idx[k];
          const int slot = i >= 0 ? cells[i] + 1 : out_slot;
          const float c = tab_c[slot], p = tab_p[slot];
          col[k] = s == 0 ? c : std::max(col[k], c);
          pen[k] = s == 0 ? p : std::max(pen[k], p);
        }
      }
      combine_lanes(n, cw, part, ground, col, pen, bad, o);
      if (nav_.w_clearance > 0.f) {
        // The clearance ring: the share of its points in cells that count as occupied.
        const float rc = static_cast<float>(clearance_radius_);
        for (int s = 0; s < quad::kClearancePoints; ++s) {
          float d[3];
          quad::clearance_offset(s, rc, d);
          grid_index_lanes(n, gc, d[0], d[1], d[2], X(quad::kX), X(quad::kY), X(quad::kZ), idx);
          for (int k = 0; k < n; ++k) {
            const int i = idx[k];
            const float c = tab_c[i >= 0 ? cells[i] + 1 : out_slot];
            share[k] = s == 0 ? c : share[k] + c;
          }
        }
        for (int k = 0; k < n; ++k) share[k] = bad[k] != 0.f ? 0.f : share[k] * (1.f / quad::kClearancePoints);
        add_clearance_lanes(n, nav_.w_clearance, share, o);
      }
    }
  }
}

void QuadrotorNavigationCost::terminal_cost(const BatchView<const float>& x_final,
                                            float* out) const {
  const float w = static_cast<float>(terminal_weight_);
  if (w == 0.f) {
    for (int k = 0; k < x_final.lanes; ++k) out[k] = 0.f;
    return;
  }
  float xs[quad::kStateDim];
  for (int k = 0; k < x_final.lanes; ++k) {
    for (int i = 0; i < quad::kStateDim; ++i) xs[i] = x_final(0, i, k);
    const float g = quad::nav_goal_term(nav_, xs);
    out[k] = (g == g) ? w * g : nav_.w_collision;
  }
}

}  // namespace plugins
}  // namespace mppi
