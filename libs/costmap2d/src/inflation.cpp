// inflation.cpp - exact-distance inflation (Felzenszwalb-Huttenlocher squared
// distance transform on the window of influence: per-column distances by two
// sweeps, then the exact 1D lower envelope along each row).
#include "mppi/costmap2d/inflation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mppi {
namespace costmap2d {
namespace {

constexpr double kInf = 1e20;
constexpr double kMaxCellRadius = 1e4;

// 1D squared distance transform of f[0..n) into d[0..n); v, z scratch (n, n+1).
void dt1d(const double* f, int n, double* d, int* v, double* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    double s;
    while (true) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k] && k > 0) {
        --k;
        continue;
      }
      if (s <= z[k]) {  // k == 0 and z[0] = -inf: cannot happen, kept for safety
        k = -1;
      }
      break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q) - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

bool InflationParams::validate(std::string* error, double resolution) const {
  std::ostringstream os;
  auto bad = [](double x) { return !(std::isfinite(x) && x >= 0.0); };
  if (bad(inflation_radius)) {
    os << "inflation_radius " << inflation_radius << " m: must be finite and >= 0";
  } else if (bad(cost_scaling_factor)) {
    os << "cost_scaling_factor " << cost_scaling_factor << " 1/m: must be finite and >= 0";
  } else if (bad(inscribed_radius)) {
    os << "inscribed_radius " << inscribed_radius << " m: must be finite and >= 0";
  } else if (inscribed_radius > inflation_radius) {
    os << "inscribed_radius " << inscribed_radius << " m exceeds inflation_radius "
       << inflation_radius << " m: set inflation_radius >= the footprint's inscribed radius";
  } else if (resolution > 0.0 && inflation_radius / resolution > kMaxCellRadius) {
    os << "inflation_radius " << inflation_radius << " m is " << inflation_radius / resolution
       << " cells at resolution " << resolution << " m: at most " << kMaxCellRadius
       << " cells; use a smaller radius or a coarser map";
  } else {
    return true;
  }
  if (error) *error = os.str();
  return false;
}

std::uint8_t inflation_cost(double distance_cells, double resolution, const InflationParams& p) {
  if (distance_cells == 0.0) return LETHAL_OBSTACLE;
  const double d = distance_cells * resolution;
  if (d <= p.inscribed_radius) return INSCRIBED_INFLATED_OBSTACLE;
  const double factor = std::exp(-1.0 * p.cost_scaling_factor * (d - p.inscribed_radius));
  return static_cast<std::uint8_t>((INSCRIBED_INFLATED_OBSTACLE - 1) * factor);
}

InflationLayer::InflationLayer(const InflationParams& p) { set_params(p); }

void InflationLayer::set_params(const InflationParams& p) {
  std::string err;
  if (!p.validate(&err)) throw std::invalid_argument(err);
  p_ = p;
  prepared_resolution_ = -1.0;
}

void InflationLayer::prepare(double resolution) {
  if (resolution == prepared_resolution_) return;
  std::string err;
  if (!p_.validate(&err, resolution)) throw std::invalid_argument(err);
  cell_radius_ = static_cast<int>(std::max(0.0, std::ceil(p_.inflation_radius / resolution)));
  const std::size_t n = static_cast<std::size_t>(cell_radius_) * cell_radius_ + 1;
  cost_by_d2_.resize(n);
  for (std::size_t d2 = 0; d2 < n; ++d2)
    cost_by_d2_[d2] = inflation_cost(std::sqrt(static_cast<double>(d2)), resolution, p_);
  prepared_resolution_ = resolution;
}

void InflationLayer::inflate(const Costmap2D& in, Costmap2D* out) {
  prepare(in.resolution());
  if (out->geometry() != in.geometry()) out->reset(in.geometry(), FREE_SPACE);
  out->set_outside(in.outside());
  recompute(in, in.full_window(), out);
  out->mark_all_dirty();
}

void InflationLayer::update(const Costmap2D& in, const Window& changed, Costmap2D* out) {
  prepare(in.resolution());
  if (out->geometry() != in.geometry()) {
    inflate(in, out);
    return;
  }
  out->set_outside(in.outside());
  const Window t = changed.grown(cell_radius_).clipped(in.nx(), in.ny());
  if (t.empty()) return;
  recompute(in, t, out);
  out->mark_dirty(t);
}

void InflationLayer::update(const Costmap2D& in, const std::vector<Window>& changed, Costmap2D* out) {
  for (const Window& w : changed) update(in, w, out);
}

void InflationLayer::update(const Costmap2D& in, Costmap2D* out) {
  if (in.all_dirty()) inflate(in, out);
  else update(in, in.dirty_windows(), out);
}

void InflationLayer::recompute(const Costmap2D& in, const Window& t, Costmap2D* out) {
  const int R = cell_radius_;
  const int nx = in.nx(), ny = in.ny();
  const std::uint8_t* src = in.data();
  std::uint8_t* dst = out->mutable_data();
  // Every source within R of a target cell lies in the target grown by R.
  const Window b = t.grown(R).clipped(nx, ny);
  const int bw = b.x1 - b.x0, bh = b.y1 - b.y0;
  const std::size_t bn = static_cast<std::size_t>(bw) * bh;
  if (col_dist_.size() < bn) col_dist_.resize(bn);
  const std::size_t line = static_cast<std::size_t>(std::max(bw, bh));
  if (f_.size() < line) {
    f_.resize(line);
    col_.resize(line);
    z_.resize(line + 1);
    v_.resize(line);
  }
  if (R == 0) {
    // Only the sources themselves (d == 0) are inflated.
    for (int y = t.y0; y < t.y1; ++y)
      for (int x = t.x0; x < t.x1; ++x) {
        const std::size_t i = in.index(x, y);
        const std::uint8_t v = src[i];
        const std::uint8_t c = is_source(v) ? LETHAL_OBSTACLE : FREE_SPACE;
        dst[i] = v == NO_INFORMATION ? (c >= INSCRIBED_INFLATED_OBSTACLE ? c : v) : std::max(v, c);
      }
    return;
  }
  // Columns: distance along y to the nearest source of the same column, by a
  // forward and a backward sweep over whole rows (contiguous, vectorisable).
  constexpr std::int32_t kFar = 1 << 29;
  std::int32_t* g = col_dist_.data();
  for (int y = 0; y < bh; ++y) {
    const std::uint8_t* s = src + in.index(b.x0, b.y0 + y);
    std::int32_t* row = g + static_cast<std::size_t>(y) * bw;
    const std::int32_t* prev = y > 0 ? row - bw : nullptr;
    for (int x = 0; x < bw; ++x)
      row[x] = is_source(s[x]) ? 0 : (prev ? std::min(prev[x] + 1, kFar) : kFar);
  }
  for (int y = bh - 2; y >= 0; --y) {
    std::int32_t* row = g + static_cast<std::size_t>(y) * bw;
    const std::int32_t* next = row + bw;
    for (int x = 0; x < bw; ++x) row[x] = std::min(row[x], next[x] + 1);
  }
  // Rows: only those of the target are needed.
  const double r2 = static_cast<double>(R) * R;
  for (int y = t.y0; y < t.y1; ++y) {
    const std::int32_t* gr = g + static_cast<std::size_t>(y - b.y0) * bw;
    for (int x = 0; x < bw; ++x) f_[x] = gr[x] >= kFar ? kInf : double(gr[x]) * gr[x];
    dt1d(f_.data(), bw, col_.data(), v_.data(), z_.data());
    for (int x = t.x0; x < t.x1; ++x) {
      const double d2 = col_[x - b.x0];
      const std::uint8_t c = d2 <= r2 ? cost_by_d2_[static_cast<std::size_t>(d2)] : FREE_SPACE;
      const std::size_t i = in.index(x, y);
      const std::uint8_t v = src[i];
      if (v == NO_INFORMATION) {
        const bool take = p_.inflate_unknown ? c > FREE_SPACE : c >= INSCRIBED_INFLATED_OBSTACLE;
        dst[i] = take ? c : v;
      } else {
        dst[i] = std::max(v, c);
      }
    }
  }
}

}  // namespace costmap2d
}  // namespace mppi
