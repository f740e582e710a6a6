#include "solid_fea/packing/mesh_gap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

namespace lbfea::solid::packing {

using Vec3 = Eigen::Vector3d;

namespace {

double clamp01(double v) {
  return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
}

/// Squared distance of p from triangle (a, b, c) (Ericson 5.1.5).
double point_triangle2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (p - (a + d1 / (d1 - d3) * ab)).squaredNorm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (p - (a + d2 / (d2 - d6) * ac)).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).squaredNorm();
  const double den = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * den) + ac * (vc * den))).squaredNorm();
}

/// Squared distance between segments [p1, q1] and [p2, q2] (Ericson 5.1.9).
double segment_segment2(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(r);
  constexpr double eps = 1e-300;
  double s = 0.0, t = 0.0;
  if (a <= eps && e <= eps) return r.squaredNorm();
  if (a <= eps) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 0.0 ? clamp01((b * f - c * e) / den) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).squaredNorm();
}

/// Segment [p, q] crosses triangle (a, b, c) (Moller-Trumbore, the parameter kept in [0, 1]).
bool segment_crosses(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = b - a, e2 = c - a, d = q - p;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;  // parallel: an in-plane crossing is an edge distance 0
  const double f = 1.0 / det;
  const Vec3 s = p - a;
  const double u = f * s.dot(h);
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 qv = s.cross(e1);
  const double v = f * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = f * e2.dot(qv);
  return t >= 0.0 && t <= 1.0;
}

}  // namespace

double triangle_distance(const Vec3* a, const Vec3* b) {
  for (int i = 0; i < 3; ++i) {
    if (segment_crosses(a[i], a[(i + 1) % 3], b[0], b[1], b[2])) return 0.0;
    if (segment_crosses(b[i], b[(i + 1) % 3], a[0], a[1], a[2])) return 0.0;
  }
  double d2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    d2 = std::min(d2, point_triangle2(a[i], b[0], b[1], b[2]));
    d2 = std::min(d2, point_triangle2(b[i], a[0], a[1], a[2]));
    for (int j = 0; j < 3; ++j)
      d2 = std::min(d2, segment_segment2(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
  }
  return std::sqrt(d2);
}

double surface_gap(const Eigen::Matrix3Xd& xa, const Triangles& ta, const Eigen::Matrix3Xd& xb,
                   const Triangles& tb, double cutoff) {
  using Box = Eigen::AlignedBox3d;
  auto boxes = [](const Eigen::Matrix3Xd& x, const Triangles& t, Box& all) {
    std::vector<Box> b(t.size());
    for (std::size_t k = 0; k < t.size(); ++k) {
      for (int v : t[k]) b[k].extend(Vec3(x.col(v)));
      all.extend(b[k]);
    }
    return b;
  };
  Box all_a, all_b;
  const std::vector<Box> ba = boxes(xa, ta, all_a), bb = boxes(xb, tb, all_b);
  // An upper bound first (the closest pair of vertices), so that the culling bites at once.
  double best = cutoff;
  for (long i = 0; i < xa.cols(); ++i) {
    if (all_b.exteriorDistance(Vec3(xa.col(i))) >= best) continue;
    for (long j = 0; j < xb.cols(); ++j) best = std::min(best, (xa.col(i) - xb.col(j)).norm());
  }
  std::vector<std::size_t> near_a, near_b;
  for (std::size_t k = 0; k < ta.size(); ++k)
    if (ba[k].exteriorDistance(all_b) < best) near_a.push_back(k);
  for (std::size_t k = 0; k < tb.size(); ++k)
    if (bb[k].exteriorDistance(all_a) < best) near_b.push_back(k);
  Vec3 pa[3], pb[3];
  for (std::size_t i : near_a) {
    for (int v = 0; v < 3; ++v) pa[v] = xa.col(ta[i][std::size_t(v)]);
    for (std::size_t j : near_b) {
      if (ba[i].exteriorDistance(bb[j]) >= best) continue;
      for (int v = 0; v < 3; ++v) pb[v] = xb.col(tb[j][std::size_t(v)]);
      best = std::min(best, triangle_distance(pa, pb));
      if (best == 0.0) return 0.0;
    }
  }
  return best;
}

bool inside_surface(const Eigen::Matrix3Xd& x, const Triangles& t, const Vec3& p) {
  double omega = 0.0;  // Van Oosterom & Strackee's solid angle of each triangle
  for (const auto& tri : t) {
    const Vec3 a = x.col(tri[0]) - p, b = x.col(tri[1]) - p, c = x.col(tri[2]) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    omega += 2.0 * std::atan2(num, den);
  }
  return std::lround(omega / (4.0 * std::numbers::pi)) == 1;
}

}  // namespace lbfea::solid::packing
