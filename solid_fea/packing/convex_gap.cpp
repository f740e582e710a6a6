#include "solid_fea/packing/convex_gap.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace lbfea::solid::packing {

VertexSet::VertexSet(const std::vector<Vec3>& v) {
  x_.reserve(v.size());
  y_.reserve(v.size());
  z_.reserve(v.size());
  for (const Vec3& p : v) {
    x_.push_back(p.x());
    y_.push_back(p.y());
    z_.push_back(p.z());
    radius_ = std::max(radius_, std::sqrt(p.dot(p)));
  }
}

double VertexSet::support(const Vec3& d, long* index) const {
  const double dx = d.x(), dy = d.y(), dz = d.z();
  const double* x = x_.data();
  const double* y = y_.data();
  const double* z = z_.data();
  const std::size_t n = x_.size();
  // Two passes: the maximum (a reduction the compiler vectorises), then its first index (the
  // same arithmetic, so the same values).
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double s = dx * x[i] + dy * y[i] + dz * z[i];
    best = s > best ? s : best;
  }
  if (index) {
    *index = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (dx * x[i] + dy * y[i] + dz * z[i] == best) {
        *index = long(i);
        break;
      }
  }
  return best;
}

double PlacedHull::support(const Vec3& d) const {
  const Vec3 db = rotation.transpose() * d;
  return d.dot(centre) + scale * vertices->support(db);
}

Vec3 PlacedHull::support_point(const Vec3& d) const {
  long i = 0;
  vertices->support(rotation.transpose() * d, &i);
  return centre + scale * (rotation * vertices->vertex(i));
}

double axis_gap(const PlacedHull& a, const PlacedHull& b, const Vec3& n) {
  return -b.support(-n) - a.support(n);
}

namespace {

/// A simplex of points of the Minkowski difference D = A - B, and the point of it closest to the
/// origin (Ericson, Real-Time Collision Detection, 5.1.2 and 5.1.6).
struct Simplex {
  Vec3 p[4];
  int n = 0;
};

Vec3 closest_on_segment(Simplex& s) {
  const Vec3 a = s.p[0], b = s.p[1], ab = b - a;
  const double den = ab.dot(ab);
  const double t = den > 0.0 ? -a.dot(ab) / den : 0.0;
  if (t <= 0.0) {
    s.n = 1;
    return a;
  }
  if (t >= 1.0) {
    s.p[0] = b;
    s.n = 1;
    return b;
  }
  return a + t * ab;
}

/// Closest point of triangle (a, b, c) to the origin; `keep` gets the vertices it depends on.
Vec3 closest_on_triangle(const Vec3& a, const Vec3& b, const Vec3& c, Vec3* keep, int& nkeep) {
  const Vec3 ab = b - a, ac = c - a;
  const double d1 = -ab.dot(a), d2 = -ac.dot(a);
  if (d1 <= 0.0 && d2 <= 0.0) {
    keep[0] = a;
    nkeep = 1;
    return a;
  }
  const double d3 = -ab.dot(b), d4 = -ac.dot(b);
  if (d3 >= 0.0 && d4 <= d3) {
    keep[0] = b;
    nkeep = 1;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    keep[0] = a;
    keep[1] = b;
    nkeep = 2;
    return a + v * ab;
  }
  const double d5 = -ab.dot(c), d6 = -ac.dot(c);
  if (d6 >= 0.0 && d5 <= d6) {
    keep[0] = c;
    nkeep = 1;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    keep[0] = a;
    keep[1] = c;
    nkeep = 2;
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    keep[0] = b;
    keep[1] = c;
    nkeep = 2;
    return b + w * (c - b);
  }
  const double den = 1.0 / (va + vb + vc);
  keep[0] = a;
  keep[1] = b;
  keep[2] = c;
  nkeep = 3;
  return a + ab * (vb * den) + ac * (vc * den);
}

/// True when the origin and `opposite` lie strictly on different sides of plane (a, b, c).
bool origin_outside(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& opposite) {
  const Vec3 n = (b - a).cross(c - a);
  const double sp = -a.dot(n), sd = (opposite - a).dot(n);
  return sp * sd < 0.0;
}

/// Reduces the simplex to the smallest face that holds its closest point to the origin; false
/// when the origin is inside a tetrahedron (the hulls overlap).
bool closest(Simplex& s, Vec3& v) {
  if (s.n == 1) {
    v = s.p[0];
    return true;
  }
  if (s.n == 2) {
    v = closest_on_segment(s);
    return true;
  }
  Vec3 keep[3];
  int nkeep = 0;
  if (s.n == 3) {
    v = closest_on_triangle(s.p[0], s.p[1], s.p[2], keep, nkeep);
    for (int i = 0; i < nkeep; ++i) s.p[i] = keep[i];
    s.n = nkeep;
    return true;
  }
  const Vec3 &a = s.p[0], &b = s.p[1], &c = s.p[2], &d = s.p[3];
  const Vec3 faces[4][4] = {{a, b, c, d}, {a, c, d, b}, {a, d, b, c}, {b, d, c, a}};
  double best = std::numeric_limits<double>::infinity();
  Vec3 best_keep[3];
  int best_n = 0;
  bool outside = false;
  for (const auto& f : faces) {
    if (!origin_outside(f[0], f[1], f[2], f[3])) continue;
    outside = true;
    const Vec3 q = closest_on_triangle(f[0], f[1], f[2], keep, nkeep);
    const double dq = q.dot(q);
    if (dq < best) {
      best = dq;
      v = q;
      best_n = nkeep;
      for (int i = 0; i < nkeep; ++i) best_keep[i] = keep[i];
    }
  }
  if (!outside) return false;
  for (int i = 0; i < best_n; ++i) s.p[i] = best_keep[i];
  s.n = best_n;
  return true;
}

/// GJK on D = A - B. Returns the best certified lower bound of the distance found, stopping as
/// soon as it reaches `enough` or the upper bound |v| falls below `hopeless`.
double gjk(const PlacedHull& a, const PlacedHull& b, double enough, double hopeless, Vec3& axis) {
  auto support_d = [&](const Vec3& d) -> Vec3 { return a.support_point(d) - b.support_point(-d); };
  double best = -std::numeric_limits<double>::infinity();
  Vec3 best_axis = axis;
  Simplex s;
  s.p[0] = support_d(axis);
  s.n = 1;
  Vec3 v = s.p[0];
  constexpr int kMaxIterations = 64;
  for (int it = 0; it < kMaxIterations; ++it) {
    const double vv = v.dot(v);
    if (vv <= 1e-24) break;  // the origin is on the simplex: touching or overlapping
    const double upper = std::sqrt(vv);
    const Vec3 w = support_d(-v);
    const double lower = v.dot(w) / upper;
    if (lower > best) {
      best = lower;
      best_axis = -v / upper;
    }
    if (best >= enough || upper < hopeless) break;
    if (vv - v.dot(w) <= 1e-12 * vv) break;  // converged: |v| is the distance to round-off
    s.p[s.n++] = w;
    if (!closest(s, v)) break;  // origin inside the tetrahedron: overlap
  }
  if (best > -std::numeric_limits<double>::infinity()) axis = best_axis;
  return best;
}

}  // namespace

namespace {
/// A usable start axis: the one given, or the line of centres.
void ensure_axis(const PlacedHull& a, const PlacedHull& b, Vec3& axis) {
  if (axis.dot(axis) > 0.5) return;
  const Vec3 d = b.centre - a.centre;
  const double n = std::sqrt(d.dot(d));
  axis = n > 0.0 ? Vec3(d / n) : Vec3::UnitX();
}
}  // namespace

bool separated(const PlacedHull& a, const PlacedHull& b, double gap, Vec3& axis) {
  ensure_axis(a, b, axis);
  if (axis_gap(a, b, axis) >= gap) return true;
  Vec3 n = axis;
  if (gjk(a, b, gap, gap, n) >= gap) {
    axis = n;
    return true;
  }
  return false;
}

double hull_distance(const PlacedHull& a, const PlacedHull& b, Vec3& axis) {
  const double inf = std::numeric_limits<double>::infinity();
  ensure_axis(a, b, axis);
  const double d = gjk(a, b, inf, -inf, axis);
  return std::isfinite(d) ? d : -inf;
}

}  // namespace lbfea::solid::packing
