#include "fluid_lbm/link/link_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/link/detail/crossing.hpp"

namespace lbfea::fluid {

namespace {

using namespace link_detail;

V3 axpy(V3 p, double s, V3 d) {
  return {p.x + s * d.x, p.y + s * d.y, p.z + s * d.z};
}
double norm2(V3 a) {
  return dot(a, a);
}

/// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5). A
/// degenerate triangle gives 0: it is kept as a candidate rather than judged.
double point_triangle2(V3 p, V3 a, V3 b, V3 c) {
  const V3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm2(ap);
  const V3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm2(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    if (d1 - d3 <= 0) return 0.0;
    return norm2(sub(p, axpy(a, d1 / (d1 - d3), ab)));
  }
  const V3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm2(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    if (d2 - d6 <= 0) return 0.0;
    return norm2(sub(p, axpy(a, d2 / (d2 - d6), ac)));
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    if (den <= 0) return 0.0;
    return norm2(sub(p, axpy(b, (d4 - d3) / den, sub(c, b))));
  }
  const double den = va + vb + vc;
  if (!(den > 0)) return 0.0;
  return norm2(sub(p, axpy(axpy(a, vb / den, ab), vc / den, ac)));
}

/// Squared distance between segments p1q1 and p2q2 (Ericson 5.1.9).
double segment_segment2(V3 p1, V3 q1, V3 p2, V3 q2) {
  const V3 d1 = sub(q1, p1), d2 = sub(q2, p2), r = sub(p1, p2);
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  constexpr double eps = 1e-300;
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return norm2(r);
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = dot(d1, r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = dot(d1, d2), den = a * e - b * b;
      s = den > 0 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return norm2(sub(axpy(p1, s, d1), axpy(p2, t, d2)));
}

/// Squared distance between segment pq and triangle abc: the nearest pair has a segment end, a
/// point on a triangle edge, or (when they cross) the crossing point, which is where pq meets the
/// triangle's plane.
double segment_triangle2(V3 p, V3 q, V3 a, V3 b, V3 c) {
  double d = std::min(point_triangle2(p, a, b, c), point_triangle2(q, a, b, c));
  d = std::min({d, segment_segment2(p, q, a, b), segment_segment2(p, q, b, c),
                segment_segment2(p, q, c, a)});
  const V3 n = cross(sub(b, a), sub(c, a));
  const double sp = dot(n, sub(p, a)), sq = dot(n, sub(q, a));
  if ((sp <= 0 && sq >= 0) || (sp >= 0 && sq <= 0)) {
    const double den = sp - sq;
    const V3 x = den != 0 ? axpy(p, sp / den, sub(q, p)) : p;
    d = std::min(d, point_triangle2(x, a, b, c));
  }
  return d;
}

bool same_lattice(const LatticeExtent& a, const LatticeExtent& b) {
  return a.nx == b.nx && a.ny == b.ny && a.nz == b.nz && a.periodic == b.periodic &&
         a.sheared == b.sheared;
}

}  // namespace

LinkTracker::LinkTracker(double skin, bool adaptive) : skin_(skin), adaptive_(adaptive) {
  if (!(skin > 1e-3 && skin < 1.0))
    throw std::invalid_argument("link tracker: skin must lie in (0.001, 1) lattice spacings");
}

bool LinkTracker::still_valid(const LatticeExtent& L, const SurfaceView& s) const {
  if (rebuilds_ == 0 || !same_lattice(L, lattice_) || s.xyz.size() != reference_.size() ||
      s.triangles.size() != triangles_.size() ||
      !std::equal(s.triangles.begin(), s.triangles.end(), triangles_.begin()))
    return false;
  // A little below the skin: the crossing test accepts points 1e-12 outside a triangle.
  const double limit = (skin_ - 1e-6) * (skin_ - 1e-6);
  for (std::size_t k = 0; k + 2 < reference_.size(); k += 3) {
    const double dx = s.xyz[k] - reference_[k], dy = s.xyz[k + 1] - reference_[k + 1],
                 dz = s.xyz[k + 2] - reference_[k + 2];
    if (dx * dx + dy * dy + dz * dz >= limit) return false;
  }
  return true;
}

void LinkTracker::rebuild(const LatticeExtent& L, const SurfaceView& s) {
  // The surface moved a skin in steps_ steps: size the next skin for kStepsPerList steps (only when
  // the same surface moved on; a new lattice or mesh keeps the skin).
  if (adaptive_ && rebuilds_ > 0 && steps_ > 0 && same_lattice(L, lattice_) &&
      s.xyz.size() == reference_.size())
    skin_ = std::clamp(skin_ * double(kStepsPerList) / double(steps_), kMinSkin, kMaxSkin);
  steps_ = 0;
  ++rebuilds_;
  lattice_ = L;
  reference_.assign(s.xyz.begin(), s.xyz.end());
  triangles_.assign(s.triangles.begin(), s.triangles.end());
  groups_.clear();
  cand_.clear();
  struct Raw {
    std::int64_t key;  ///< node * 32 + dir
    std::int64_t far;
    std::uint32_t of;  ///< 2 * candidate + (reverse ? 1 : 0)
  };
  std::vector<Raw> raw;
  const double reach2 = (skin_ + 1e-9) * (skin_ + 1e-9);
  const std::int64_t triangles = static_cast<std::int64_t>(s.triangle_count());
  for (std::int64_t t = 0; t < triangles; ++t) {
    const V3 a = vertex(s, s.triangles[3 * t]), b = vertex(s, s.triangles[3 * t + 1]),
             c = vertex(s, s.triangles[3 * t + 2]);
    const double mn[3] = {std::min({a.x, b.x, c.x}) - skin_, std::min({a.y, b.y, c.y}) - skin_,
                          std::min({a.z, b.z, c.z}) - skin_};
    const double mx[3] = {std::max({a.x, b.x, c.x}) + skin_, std::max({a.y, b.y, c.y}) + skin_,
                          std::max({a.z, b.z, c.z}) + skin_};
    const V3 e1 = sub(b, a), e2 = sub(c, a), nrm = cross(e1, e2);
    const double area2 = std::sqrt(norm2(nrm));  // twice the area
    const double pad =
        skin_ * area2 + 1e-9 * (std::abs(nrm.x) + std::abs(nrm.y) + std::abs(nrm.z)) + 1e-12;
    // Heights onto the edges opposite b, c and a: a point within R of the triangle in its plane
    // has barycentrics u >= -R / h_b, v >= -R / h_c, 1 - u - v >= -R / h_a.
    const double h_b = area2 / std::sqrt(norm2(e2)), h_c = area2 / std::sqrt(norm2(e1)),
                 h_a = area2 / std::sqrt(norm2(sub(c, b)));
    const bool degenerate = !(area2 > 1e-12);
    const double inv_nx = std::abs(nrm.x) > 1e-12 ? 1.0 / nrm.x : 0.0;
    for (int i = 1; i <= d3q19::kPairs; ++i) {
      const V3 dir{double(d3q19::c[i][0]), double(d3q19::c[i][1]), double(d3q19::c[i][2])};
      // A cheap necessary condition first, from where the segment's line meets the plane (u, v
      // barycentric, at q along e_i): a point of the segment within the skin of the triangle is
      // within skin / |e_i . n| of that point along the line (|t - q| <= tau) and, projected on the
      // plane, within skin + tau |e_i in-plane| of the triangle. Grazing families (|e_i . n| small)
      // and degenerate triangles skip it; the exact distance decides all.
      const V3 pv = cross(dir, e2);
      const double det = dot(e1, pv);
      const double en = degenerate ? 0.0 : std::abs(det) / area2;
      const bool prefilter = en > 0.1;
      const double tau = prefilter ? skin_ / en : 0.0;
      const double reach_in_plane =
          skin_ + tau * std::sqrt(std::max(0.0, norm2(dir) - en * en)) + 1e-9;
      const double u_min = prefilter ? -reach_in_plane / h_b : 0.0,
                   v_min = prefilter ? -reach_in_plane / h_c : 0.0,
                   w_min = prefilter ? -reach_in_plane / h_a : 0.0;
      const double inv = prefilter ? 1.0 / det : 0.0;
      int lo[3], hi[3];
      for (int d = 0; d < 3; ++d) {
        const int e = d3q19::c[i][d];
        lo[d] = static_cast<int>(std::ceil(mn[d] - (e > 0 ? 1.0 : 0.0)));
        hi[d] = static_cast<int>(std::floor(mx[d] + (e < 0 ? 1.0 : 0.0)));
      }
      // A segment within the skin of the triangle has a point within the skin of its plane.
      const double reach = -dot(nrm, dir);
      const double s_lo = std::min(0.0, reach) - pad, s_hi = std::max(0.0, reach) + pad;
      const std::uint32_t begin = std::uint32_t(cand_.size());
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y) {
          int x0 = lo[0], x1 = hi[0];
          if (std::abs(nrm.x) > 1e-12) {
            const double k = nrm.y * (y - a.y) + nrm.z * (z - a.z) - nrm.x * a.x;
            double xa = (s_lo - k) * inv_nx, xb = (s_hi - k) * inv_nx;
            if (xa > xb) std::swap(xa, xb);
            x0 = std::max(x0, static_cast<int>(std::ceil(xa)));
            x1 = std::min(x1, static_cast<int>(std::floor(xb)));
          }
          for (int x = x0; x <= x1; ++x) {
            const V3 p{double(x), double(y), double(z)};
            if (prefilter) {
              const V3 tv = sub(p, a), qv = cross(tv, e1);
              const double u = dot(tv, pv) * inv, v = dot(dir, qv) * inv, q = dot(e2, qv) * inv;
              if (q < -tau - 1e-9 || q > 1.0 + tau + 1e-9 || u < u_min || v < v_min ||
                  1.0 - u - v < w_min)
                continue;
            }
            if (segment_triangle2(p, axpy(p, 1.0, dir), a, b, c) > reach2) continue;
            SegmentLinks ends;
            if (!segment_links(L, x, y, z, i, ends)) continue;
            const std::uint32_t k = std::uint32_t(cand_.size());
            cand_.push_back({x, y, z, -1, -1});
            if (ends.forward) raw.push_back({ends.from * 32 + i, ends.to, 2 * k});
            if (ends.reverse)
              raw.push_back({ends.to * 32 + d3q19::opposite(i), ends.from, 2 * k + 1});
          }
        }
      if (cand_.size() > begin)
        groups_.push_back({std::int32_t(t), i, begin, std::uint32_t(cand_.size())});
    }
  }
  std::sort(raw.begin(), raw.end(), [](const Raw& l, const Raw& r) { return l.key < r.key; });
  links_.clear();
  std::int64_t last = -1;
  for (const Raw& r : raw) {
    if (r.key != last) links_.push_back({r.key / 32, r.far, std::int32_t(r.key % 32), -1});
    last = r.key;
    Candidate& c = cand_[r.of / 2];
    (r.of % 2 == 0 ? c.forward : c.reverse) = std::int32_t(links_.size() - 1);
  }
  // A candidate's two links are each other's reverse (across a Lees-Edwards face only one of
  // them is this box's: its reverse stays -1).
  for (const Candidate& c : cand_) {
    if (c.forward >= 0) links_[std::size_t(c.forward)].reverse = c.reverse;
    if (c.reverse >= 0) links_[std::size_t(c.reverse)].reverse = c.forward;
  }
  best_.resize(links_.size());
  out_index_.resize(links_.size());
}

bool LinkTracker::refresh(const LatticeExtent& L, const SurfaceView& s) {
  if (still_valid(L, s)) return false;
  rebuild(L, s);
  return true;
}

const std::vector<LinkCut>& LinkTracker::find(const LatticeExtent& L, const SurfaceView& s,
                                              LinkSide side) {
  refresh(L, s);
  ++steps_;
  for (Best& b : best_) b.q = 2.0;
  // Keeps the nearest crossing, and on a tie the lowest triangle, as find_cut_links's sort.
  const auto keep = [](Best& b, double q, double b1, double b2, std::int32_t triangle) {
    if (q < b.q || (q == b.q && triangle < b.triangle)) b = {q, b1, b2, triangle};
  };
  // Groups come in the order of the links they write; what the families of one triangle share is
  // computed once when the triangle's groups are consecutive.
  std::int32_t current = -1;
  FamilyTest::Triangle tri({0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  for (const Group& g : groups_) {
    if (g.triangle != current) {
      const std::int32_t* t = &s.triangles[3 * std::size_t(g.triangle)];
      tri = FamilyTest::Triangle(vertex(s, t[0]), vertex(s, t[1]), vertex(s, t[2]));
      current = g.triangle;
    }
    const FamilyTest f(tri, g.family, side);
    if (f.parallel) continue;
    for (std::uint32_t k = g.begin; k < g.end; ++k) {
      const Candidate& c = cand_[k];
      double q, b1, b2;
      bool forward, reverse;
      // The crossing test first (most candidates fail it), then the search's pruning.
      if (!f.cross_at(c.x, c.y, c.z, q, b1, b2, forward, reverse) || !f.visits(c.x, c.y, c.z))
        continue;
      if (forward && c.forward >= 0) keep(best_[std::size_t(c.forward)], q, b1, b2, g.triangle);
      if (reverse && c.reverse >= 0)
        keep(best_[std::size_t(c.reverse)], 1.0 - q, b1, b2, g.triangle);
    }
  }
  out_.clear();
  out_link_.clear();
  for (std::size_t k = 0; k < links_.size(); ++k) {
    const Best& b = best_[k];
    if (b.q > 1.0) {
      out_index_[k] = -1;
      continue;
    }
    out_index_[k] = std::int32_t(out_.size());
    out_.push_back({links_[k].node, links_[k].dir, b.triangle, b.q, b.b1, b.b2});
    out_link_.push_back(std::int32_t(k));
  }
  reverse_.resize(out_.size());
  far_.resize(out_.size());
  for (std::size_t k = 0; k < out_.size(); ++k) {
    const Link& l = links_[std::size_t(out_link_[k])];
    reverse_[k] = l.reverse < 0 ? -1 : out_index_[std::size_t(l.reverse)];
    far_[k] = l.far;
  }
  return out_;
}

}  // namespace lbfea::fluid
