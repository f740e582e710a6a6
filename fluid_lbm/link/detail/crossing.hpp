// The segment-triangle crossing test shared by the from-scratch search (find_cut_links) and the
// incremental one (LinkTracker): both must give the same links bit for bit, so both evaluate these
// inline functions, in translation units compiled alike (without FMA contraction, see
// fluid_lbm/CMakeLists.txt). Internal to fluid_lbm/link.
#pragma once

#include <algorithm>
#include <cmath>

#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/link/link_finder.hpp"

namespace lbfea::fluid::link_detail {

struct V3 {
  double x, y, z;
};
inline V3 sub(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 vertex(const SurfaceView& s, std::int32_t node) {
  return {s.xyz[3 * node], s.xyz[3 * node + 1], s.xyz[3 * node + 2]};
}

// Tolerance on barycentric coordinates: links through a shared edge are found by both triangles
// (and deduplicated) rather than missed by both through round-off.
constexpr double kEdgeTol = 1e-12;

/// What the Moller-Trumbore test of one triangle against one lattice-line family (e_i and its
/// opposite) needs, independent of the segment's start p; and which starts can reach the
/// triangle: p in [lo, hi] per axis and, per (y, z) row, x in row_range.
struct FamilyTest {
  V3 a, e1, e2, dir, pv, nrm;
  double margin = 0, inv = 0, s_lo = 0, s_hi = 0;
  bool parallel = false;  ///< link parallel to the triangle's plane: no crossing
  bool want_forward = false, want_reverse = false;
  int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};

  /// What does not depend on the family: computed once per triangle.
  struct Triangle {
    V3 a, e1, e2, nrm;
    double margin;
    int lo[3][2], hi[3][2];  ///< per axis: for e_d <= 0 and e_d > 0 (lo), e_d >= 0 and e_d < 0 (hi)
    Triangle(V3 a_, V3 b, V3 c) : a(a_) {
      e1 = sub(b, a);
      e2 = sub(c, a);
      nrm = cross(e1, e2);
      margin = 1e-9 * (std::abs(nrm.x) + std::abs(nrm.y) + std::abs(nrm.z)) + 1e-12;
      const double mn[3] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}),
                            std::min({a.z, b.z, c.z})};
      const double mx[3] = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}),
                            std::max({a.z, b.z, c.z})};
      for (int d = 0; d < 3; ++d) {
        lo[d][0] = static_cast<int>(std::ceil(mn[d] - 0.0));
        lo[d][1] = static_cast<int>(std::ceil(mn[d] - 1.0));
        hi[d][0] = static_cast<int>(std::floor(mx[d] + 0.0));
        hi[d][1] = static_cast<int>(std::floor(mx[d] + 1.0));
      }
    }
  };

  FamilyTest(const Triangle& t, int i, LinkSide side)
      : a(t.a), e1(t.e1), e2(t.e2), nrm(t.nrm), margin(t.margin) {
    dir = {double(d3q19::c[i][0]), double(d3q19::c[i][1]), double(d3q19::c[i][2])};
    pv = cross(dir, e2);
    const double det = dot(e1, pv);
    parallel = std::abs(det) < 1e-14;
    // det = -e_i . normal: positive when the link along e_i enters through the front.
    want_forward = side == LinkSide::Both || (side == LinkSide::Entering) == (det > 0.0);
    want_reverse = side == LinkSide::Both || (side == LinkSide::Entering) == (det < 0.0);
    inv = 1.0 / det;
    for (int d = 0; d < 3; ++d) {
      const int e = d3q19::c[i][d];
      lo[d] = t.lo[d][e > 0 ? 1 : 0];
      hi[d] = t.hi[d][e < 0 ? 1 : 0];
    }
    // Along x only the starts whose segment reaches the triangle's plane can cross it: the
    // signed distance s(x) = nrm . (p - a) must lie between 0 and -nrm . e_i. This only prunes
    // (with a margin); the exact test decides.
    const double reach = -dot(nrm, dir);
    s_lo = std::min(0.0, reach);
    s_hi = std::max(0.0, reach);
  }

  /// The x range of starts in row (y, z) whose segment can reach the plane (within lo/hi).
  void row_range(int y, int z, int& x0, int& x1) const {
    x0 = lo[0];
    x1 = hi[0];
    if (std::abs(nrm.x) > 1e-12) {
      const double k = nrm.y * (y - a.y) + nrm.z * (z - a.z) - nrm.x * a.x;
      double xa = (s_lo - margin - k) / nrm.x, xb = (s_hi + margin - k) / nrm.x;
      if (xa > xb) std::swap(xa, xb);
      x0 = std::max(x0, static_cast<int>(std::ceil(xa)));
      x1 = std::min(x1, static_cast<int>(std::floor(xb)));
    }
  }

  /// Whether start p lies in the pruned ranges (the from-scratch search visits exactly these).
  bool visits(int x, int y, int z) const {
    if (y < lo[1] || y > hi[1] || z < lo[2] || z > hi[2]) return false;
    int x0, x1;
    row_range(y, z, x0, x1);
    return x >= x0 && x <= x1;
  }

  /// The crossing of segment [p, p + e_i] with the triangle: false if none or not wanted;
  /// otherwise q along e_i, clamped barycentrics, and which of the two links are wanted.
  bool cross_at(int x, int y, int z, double& q, double& b1, double& b2, bool& forward,
                bool& reverse) const {
    const V3 p{double(x), double(y), double(z)};
    const V3 tv = sub(p, a);
    const double u = dot(tv, pv) * inv;
    if (u < -kEdgeTol || u > 1.0 + kEdgeTol) return false;
    const V3 qv = cross(tv, e1);
    const double v = dot(dir, qv) * inv;
    if (v < -kEdgeTol || u + v > 1.0 + kEdgeTol) return false;
    q = dot(e2, qv) * inv;
    if (!(q >= 0.0 && q <= 1.0)) return false;
    forward = want_forward && q > 0.0;
    reverse = want_reverse && q < 1.0;
    if (!forward && !reverse) return false;
    b1 = std::clamp(u, 0.0, 1.0);
    b2 = std::clamp(v, 0.0, 1.0);
    return true;
  }
};

/// Wraps (periodic) or rejects (bounded) a coordinate; returns false when outside a bounded axis.
inline bool wrap(int& c, int n, bool periodic) {
  if (periodic) {
    c %= n;
    if (c < 0) c += n;
    return true;
  }
  return c >= 0 && c < n;
}

/// The wrapped start and end nodes of the link from (x, y, z) along e_i; false when either end
/// lies beyond a bounded face.
inline bool link_ends(const LatticeExtent& L, int x, int y, int z, int i, std::int64_t& from,
                      std::int64_t& to) {
  const int n[3] = {L.nx, L.ny, L.nz};
  int w[3] = {x, y, z}, f[3];
  for (int d = 0; d < 3; ++d) {
    f[d] = w[d] + d3q19::c[i][d];
    if (!wrap(w[d], n[d], L.periodic[d]) || !wrap(f[d], n[d], L.periodic[d])) return false;
  }
  from = L.index(w[0], w[1], w[2]);
  to = L.index(f[0], f[1], f[2]);
  return true;
}

/// The lattice segment [p, p + e_i] as two links: the one from p along e_i and the one from
/// p + e_i back, each kept when it starts on the lattice. Without sheared axes both are kept or
/// neither (link_ends). Across a Lees-Edwards face (LatticeExtent::sheared) only the link whose
/// start is on the lattice is kept, its far node kAcrossShearedFace. False: neither.
struct SegmentLinks {
  bool forward = false, reverse = false;
  std::int64_t from = -1, to = -1;  ///< wrapped nodes, or kAcrossShearedFace beyond the face
};
inline bool segment_links(const LatticeExtent& L, int x, int y, int z, int i, SegmentLinks& s) {
  if (link_ends(L, x, y, z, i, s.from, s.to)) {
    s.forward = s.reverse = true;
    return true;
  }
  if (!(L.sheared[0] || L.sheared[1] || L.sheared[2])) return false;
  const int n[3] = {L.nx, L.ny, L.nz};
  int w[3] = {x, y, z}, f[3];
  bool start_on = true, end_on = true;
  for (int d = 0; d < 3; ++d) {
    f[d] = w[d] + d3q19::c[i][d];
    const bool a = wrap(w[d], n[d], L.periodic[d]), b = wrap(f[d], n[d], L.periodic[d]);
    // Beyond a wall face: no link at all.
    if ((!a || !b) && !L.sheared[std::size_t(d)]) return false;
    start_on = start_on && a;
    end_on = end_on && b;
  }
  s.forward = start_on;
  s.reverse = end_on;
  s.from = start_on ? L.index(w[0], w[1], w[2]) : kAcrossShearedFace;
  s.to = end_on ? L.index(f[0], f[1], f[2]) : kAcrossShearedFace;
  return start_on || end_on;
}

}  // namespace lbfea::fluid::link_detail
