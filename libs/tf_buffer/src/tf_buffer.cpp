// tf_buffer.cpp - see mppi/tf/tf_buffer.hpp.
#include "mppi/tf/tf_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace mppi {
namespace tf {
namespace {

// NaN/inf from the bit pattern (safe under -ffast-math).
bool finite(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return ((b >> 52) & 0x7ff) != 0x7ff;
}

std::array<double, 4> qmul(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

std::array<double, 3> qrot(const std::array<double, 4>& q, const std::array<double, 3>& v) {
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const double ux = q[0], uy = q[1], uz = q[2], w = q[3];
  const double cx = uy * v[2] - uz * v[1], cy = uz * v[0] - ux * v[2], cz = ux * v[1] - uy * v[0];
  const double ccx = uy * cz - uz * cy, ccy = uz * cx - ux * cz, ccz = ux * cy - uy * cx;
  return {v[0] + 2 * (w * cx + ccx), v[1] + 2 * (w * cy + ccy), v[2] + 2 * (w * cz + ccz)};
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

}  // namespace

Transform Transform::planar(double x, double y, double yaw) {
  Transform t;
  t.translation = {x, y, 0};
  t.rotation = {0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
  return t;
}

Transform Transform::operator*(const Transform& o) const {
  Transform r;
  const std::array<double, 3> p = qrot(rotation, o.translation);
  r.translation = {p[0] + translation[0], p[1] + translation[1], p[2] + translation[2]};
  r.rotation = qmul(rotation, o.rotation);
  return r;
}

Transform Transform::inverse() const {
  Transform r;
  r.rotation = {-rotation[0], -rotation[1], -rotation[2], rotation[3]};
  const std::array<double, 3> p = qrot(r.rotation, translation);
  r.translation = {-p[0], -p[1], -p[2]};
  return r;
}

std::array<double, 3> Transform::apply(const std::array<double, 3>& p) const {
  const std::array<double, 3> r = qrot(rotation, p);
  return {r[0] + translation[0], r[1] + translation[1], r[2] + translation[2]};
}

double Transform::yaw() const {
  const auto& q = rotation;
  return std::atan2(2.0 * (q[3] * q[2] + q[0] * q[1]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
}

std::array<double, 4> slerp(const std::array<double, 4>& a, const std::array<double, 4>& b_in, double s) {
  std::array<double, 4> b = b_in;
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {  // the short way
    for (double& v : b) v = -v;
    d = -d;
  }
  double wa, wb;
  if (d > 0.9995) {  // nearly equal: linear, then normalised
    wa = 1 - s;
    wb = s;
  } else {
    const double th = std::acos(std::min(1.0, d));
    const double sn = std::sin(th);
    wa = std::sin((1 - s) * th) / sn;
    wb = std::sin(s * th) / sn;
  }
  std::array<double, 4> r;
  double n = 0;
  for (int i = 0; i < 4; ++i) {
    r[i] = wa * a[i] + wb * b[i];
    n += r[i] * r[i];
  }
  n = std::sqrt(n);
  for (double& v : r) v /= n;
  return r;
}

Transform interpolate(const Transform& a, const Transform& b, double s) {
  Transform r;
  for (int i = 0; i < 3; ++i) r.translation[i] = a.translation[i] + s * (b.translation[i] - a.translation[i]);
  r.rotation = slerp(a.rotation, b.rotation, s);
  return r;
}

TfBuffer::TfBuffer(const TfBufferOptions& options) : options_(options) {}

std::string TfBuffer::strip(const std::string& f) { return !f.empty() && f[0] == '/' ? f.substr(1) : f; }

bool TfBuffer::refuse(std::string* why, const std::string& text) const {
  ++refused_;
  if (why) *why = text;
  return false;
}

bool TfBuffer::set_transform(const std::string& parent_in, const std::string& child_in, double stamp,
                             const Transform& t_in, bool is_static, std::string* why) {
  const std::string parent = strip(parent_in), child = strip(child_in);
  std::lock_guard<std::mutex> lk(mu_);
  if (parent.empty() || child.empty())
    return refuse(why, "transform refused: empty frame name (parent '" + parent + "', child '" + child + "')");
  if (parent == child) return refuse(why, "transform refused: frame '" + child + "' is its own parent");
  if (!finite(stamp)) return refuse(why, "transform " + parent + " -> " + child + " refused: stamp is not finite");
  Transform t = t_in;
  for (double v : t.translation)
    if (!finite(v)) return refuse(why, "transform " + parent + " -> " + child + " refused: NaN or infinite translation");
  double n = 0;
  for (double v : t.rotation) {
    if (!finite(v)) return refuse(why, "transform " + parent + " -> " + child + " refused: NaN or infinite rotation");
    n += v * v;
  }
  n = std::sqrt(n);
  if (std::fabs(n - 1.0) > 0.1)
    return refuse(why, "transform " + parent + " -> " + child + " refused: quaternion norm " + num(n) +
                           " is not within 1 +- 0.1");
  for (double& v : t.rotation) v /= n;
  const bool new_frames = !frames_.count(parent) + !frames_.count(child);
  if (frames_.size() + new_frames > options_.max_frames)
    return refuse(why, "transform " + parent + " -> " + child + " refused: more than max_frames " +
                           std::to_string(options_.max_frames) + " frames");
  // A loop: parent is child or a descendant of child (walk up from parent).
  {
    std::string f = parent;
    for (std::size_t hops = 0; hops <= edges_.size(); ++hops) {
      auto it = edges_.find(f);
      if (it == edges_.end()) break;
      if (it->second.parent == child)
        return refuse(why, "transform " + parent + " -> " + child + " refused: it would close a loop through '" +
                               f + "'");
      f = it->second.parent;
    }
  }
  Edge& e = edges_[child];
  if (e.parent != parent || e.is_static != is_static) {  // new edge, or a new parent / kind
    e.parent = parent;
    e.is_static = is_static;
    e.samples.clear();
  }
  if (is_static) {
    e.samples.clear();
    e.samples.push_back({stamp, t});
  } else {
    if (!e.samples.empty() && stamp < e.samples.back().stamp - options_.cache_time) {
      return refuse(why, "transform " + parent + " -> " + child + " refused: stamp " + num(stamp) +
                             " s is older than the buffer (newest " + num(e.samples.back().stamp) + " s, cache_time " +
                             num(options_.cache_time) + " s)");
    }
    auto it = std::lower_bound(e.samples.begin(), e.samples.end(), stamp,
                               [](const Sample& s, double v) { return s.stamp < v; });
    if (it != e.samples.end() && it->stamp == stamp) it->t = t;  // the same time again: replaced
    else e.samples.insert(it, {stamp, t});
    const double oldest = e.samples.back().stamp - options_.cache_time;
    while (e.samples.size() > 1 && (e.samples.front().stamp < oldest || e.samples.size() > options_.max_samples_per_edge))
      e.samples.pop_front();
  }
  frames_[parent] = 1;
  frames_[child] = 1;
  ++stored_;
  return true;
}

double TfBuffer::newest(const Edge& e) {
  return e.is_static ? std::numeric_limits<double>::infinity() : e.samples.back().stamp;
}

bool TfBuffer::edge_at(const std::string& child, const Edge& e, double time, Transform* out, std::string* why) const {
  if (e.is_static) {
    *out = e.samples.front().t;
    return true;
  }
  const auto& s = e.samples;
  const std::string name = e.parent + " -> " + child;
  if (time >= s.back().stamp) {
    if (time - s.back().stamp > options_.tolerance + 1e-9) {  // exactly the tolerance is still good
      if (why)
        *why = "transform " + name + " is stale: its newest sample (" + num(s.back().stamp) + " s) is " +
               num(time - s.back().stamp) + " s older than requested (" + num(time) + " s, tolerance " +
               num(options_.tolerance) + " s)";
      return false;
    }
    *out = s.back().t;
    return true;
  }
  if (time <= s.front().stamp) {
    if (s.front().stamp - time > options_.tolerance + 1e-9) {
      if (why)
        *why = "transform " + name + " at " + num(time) + " s is older than the buffer's oldest sample (" +
               num(s.front().stamp) + " s)";
      return false;
    }
    *out = s.front().t;
    return true;
  }
  auto hi = std::lower_bound(s.begin(), s.end(), time, [](const Sample& a, double v) { return a.stamp < v; });
  auto lo = hi - 1;
  const double span = hi->stamp - lo->stamp;
  *out = interpolate(lo->t, hi->t, span > 0 ? (time - lo->stamp) / span : 0.0);
  return true;
}

bool TfBuffer::lookup(const std::string& target_in, const std::string& source_in, double time, Transform* out,
                      std::string* why, double* stamp) const {
  const std::string target = strip(target_in), source = strip(source_in);
  std::lock_guard<std::mutex> lk(mu_);
  for (const std::string* f : {&target, &source}) {
    if (!frames_.count(*f)) {
      if (why) *why = "frame '" + *f + "' is unknown (no transform names it; is /tf published?)";
      return false;
    }
  }
  if (target == source) {
    *out = Transform::identity();
    if (stamp) *stamp = time;
    return true;
  }
  // Chains up to the roots.
  auto chain = [&](const std::string& from) {
    std::vector<std::string> c{from};
    for (std::size_t hops = 0; hops <= edges_.size(); ++hops) {
      auto it = edges_.find(c.back());
      if (it == edges_.end()) break;
      c.push_back(it->second.parent);
    }
    return c;
  };
  const std::vector<std::string> up_s = chain(source), up_t = chain(target);
  // The common ancestor: the first frame of source's chain that is on target's.
  std::size_t is = 0, it = 0;
  bool found = false;
  for (is = 0; is < up_s.size() && !found; ++is)
    for (it = 0; it < up_t.size(); ++it)
      if (up_s[is] == up_t[it]) {
        found = true;
        break;
      }
  if (!found) {
    if (why)
      *why = "frames '" + target + "' and '" + source + "' are not connected (roots '" + up_t.back() + "' and '" +
             up_s.back() + "')";
    return false;
  }
  --is;  // the loop's increment ran once more
  // Time 0: the latest time every dynamic edge of the chain has.
  double t = time;
  if (time == 0.0) {
    t = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < is; ++k) t = std::min(t, newest(edges_.at(up_s[k])));
    for (std::size_t k = 0; k < it; ++k) t = std::min(t, newest(edges_.at(up_t[k])));
    if (!finite(t)) t = 0.0;  // static edges only
  }
  // T(ancestor <- source) = E(up_s[is-1]) * ... * E(up_s[0]); likewise for target.
  Transform a_s, a_t, e;
  a_s = Transform::identity();
  for (std::size_t k = 0; k < is; ++k) {
    if (!edge_at(up_s[k], edges_.at(up_s[k]), t, &e, why)) return false;
    a_s = e * a_s;
  }
  a_t = Transform::identity();
  for (std::size_t k = 0; k < it; ++k) {
    if (!edge_at(up_t[k], edges_.at(up_t[k]), t, &e, why)) return false;
    a_t = e * a_t;
  }
  *out = a_t.inverse() * a_s;
  if (stamp) *stamp = t;
  return true;
}

bool TfBuffer::has_frame(const std::string& frame) const {
  std::lock_guard<std::mutex> lk(mu_);
  return frames_.count(strip(frame)) > 0;
}

std::string TfBuffer::parent_of(const std::string& child) const {
  std::lock_guard<std::mutex> lk(mu_);
  auto it = edges_.find(strip(child));
  return it == edges_.end() ? std::string() : it->second.parent;
}

std::size_t TfBuffer::frame_count() const {
  std::lock_guard<std::mutex> lk(mu_);
  return frames_.size();
}

std::uint64_t TfBuffer::refused() const {
  std::lock_guard<std::mutex> lk(mu_);
  return refused_;
}

std::uint64_t TfBuffer::stored() const {
  std::lock_guard<std::mutex> lk(mu_);
  return stored_;
}

void TfBuffer::clear() {
  std::lock_guard<std::mutex> lk(mu_);
  edges_.clear();
  frames_.clear();
}

}  // namespace tf
}  // namespace mppi
