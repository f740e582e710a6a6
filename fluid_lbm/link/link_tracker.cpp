#include "fluid_lbm/link/link_tracker.hpp"

#include <algorithm>
#include <cmath>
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

std::int64_t neighbour_of(const LatticeExtent& L, std::int64_t node, int i) {
  int x = int(node % L.nx), y = int((node / L.nx) % L.ny),
      z = int(node / (std::int64_t(L.nx) * L.ny));
  std::int64_t from, to;
  return link_ends(L, x, y, z, i, from, to) ? to : -1;
}

bool same_lattice(const LatticeExtent& a, const LatticeExtent& b) {
  return a.nx == b.nx && a.ny == b.ny && a.nz == b.nz && a.periodic == b.periodic;
}

}  // namespace

LinkTracker::LinkTracker(double skin) : skin_(skin) {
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
  ++rebuilds_;
  lattice_ = L;
  reference_.assign(s.xyz.begin(), s.xyz.end());
  triangles_.assign(s.triangles.begin(), s.triangles.end());
  groups_.clear();
  cand_.clear();
  struct Raw {
    std::int64_t node;
    std::int32_t dir, triangle;
    std::uint32_t slot_of;  ///< 2 * candidate + (reverse ? 1 : 0)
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
    const V3 nrm = cross(sub(b, a), sub(c, a));
    const double pad = skin_ * std::sqrt(norm2(nrm)) +
                       1e-9 * (std::abs(nrm.x) + std::abs(nrm.y) + std::abs(nrm.z)) + 1e-12;
    for (int i = 1; i <= d3q19::kPairs; ++i) {
      const V3 dir{double(d3q19::c[i][0]), double(d3q19::c[i][1]), double(d3q19::c[i][2])};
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
            double xa = (s_lo - k) / nrm.x, xb = (s_hi - k) / nrm.x;
            if (xa > xb) std::swap(xa, xb);
            x0 = std::max(x0, static_cast<int>(std::ceil(xa)));
            x1 = std::min(x1, static_cast<int>(std::floor(xb)));
          }
          for (int x = x0; x <= x1; ++x) {
            std::int64_t from, to;
            if (!link_ends(L, x, y, z, i, from, to)) continue;
            const V3 p{double(x), double(y), double(z)};
            if (segment_triangle2(p, axpy(p, 1.0, dir), a, b, c) > reach2) continue;
            const std::uint32_t k = std::uint32_t(cand_.size());
            cand_.push_back({x, y, z, -1, -1});
            raw.push_back({from, i, std::int32_t(t), 2 * k});
            raw.push_back({to, d3q19::opposite(i), std::int32_t(t), 2 * k + 1});
          }
        }
      if (cand_.size() > begin)
        groups_.push_back({std::int32_t(t), i, begin, std::uint32_t(cand_.size())});
    }
  }
  std::sort(raw.begin(), raw.end(), [](const Raw& l, const Raw& r) {
    if (l.node != r.node) return l.node < r.node;
    if (l.dir != r.dir) return l.dir < r.dir;
    if (l.triangle != r.triangle) return l.triangle < r.triangle;
    return l.slot_of < r.slot_of;
  });
  slots_.resize(raw.size());
  std::vector<std::int64_t> run_key;  // node * 32 + dir per run, increasing
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const std::int64_t key = raw[k].node * 32 + raw[k].dir;
    if (run_key.empty() || run_key.back() != key) run_key.push_back(key);
    slots_[k] = {raw[k].node, raw[k].dir, raw[k].triangle, std::int32_t(run_key.size() - 1)};
    Candidate& c = cand_[raw[k].slot_of / 2];
    (raw[k].slot_of % 2 == 0 ? c.forward_slot : c.reverse_slot) = std::int32_t(k);
  }
  run_reverse_.assign(run_key.size(), -1);
  for (std::size_t r = 0; r < run_key.size(); ++r) {
    const std::int64_t node = run_key[r] / 32;
    const int dir = int(run_key[r] % 32);
    const std::int64_t far = neighbour_of(L, node, dir);
    if (far < 0) continue;
    const std::int64_t want = far * 32 + d3q19::opposite(dir);
    const auto it = std::lower_bound(run_key.begin(), run_key.end(), want);
    if (it != run_key.end() && *it == want) run_reverse_[r] = std::int32_t(it - run_key.begin());
  }
  hits_.assign(slots_.size(), Hit{-1.0, 0.0, 0.0});
  run_out_.assign(run_key.size(), -1);
}

const std::vector<LinkCut>& LinkTracker::find(const LatticeExtent& L, const SurfaceView& s,
                                              LinkSide side) {
  if (!still_valid(L, s)) rebuild(L, s);
  // Every candidate writes both its slots, so no slot keeps an old crossing.
  for (const Group& g : groups_) {
    const std::int32_t* tri = &s.triangles[3 * std::size_t(g.triangle)];
    const FamilyTest f(vertex(s, tri[0]), vertex(s, tri[1]), vertex(s, tri[2]), g.family, side);
    for (std::uint32_t k = g.begin; k < g.end; ++k) {
      const Candidate& c = cand_[k];
      Hit& fw = hits_[std::size_t(c.forward_slot)];
      Hit& rv = hits_[std::size_t(c.reverse_slot)];
      fw.q = rv.q = -1.0;
      if (f.parallel || !f.visits(c.x, c.y, c.z)) continue;
      double q, b1, b2;
      bool forward, reverse;
      if (!f.cross_at(c.x, c.y, c.z, q, b1, b2, forward, reverse)) continue;
      if (forward) fw = {q, b1, b2};
      if (reverse) rv = {1.0 - q, b1, b2};
    }
  }
  // Per (node, direction) the nearest crossing; on a tie the lowest triangle (slots are sorted by
  // triangle within a run), as find_cut_links.
  out_.clear();
  out_run_.clear();
  for (std::size_t k = 0; k < slots_.size();) {
    const std::int32_t run = slots_[k].run;
    std::size_t best = slots_.size();
    for (; k < slots_.size() && slots_[k].run == run; ++k)
      if (hits_[k].q >= 0.0 && (best == slots_.size() || hits_[k].q < hits_[best].q)) best = k;
    if (best == slots_.size()) {
      run_out_[std::size_t(run)] = -1;
      continue;
    }
    run_out_[std::size_t(run)] = std::int32_t(out_.size());
    const Slot& sl = slots_[best];
    out_.push_back({sl.node, sl.dir, sl.triangle, hits_[best].q, hits_[best].b1, hits_[best].b2});
    out_run_.push_back(run);
  }
  reverse_.resize(out_.size());
  for (std::size_t k = 0; k < out_.size(); ++k) {
    const std::int32_t rr = run_reverse_[std::size_t(out_run_[k])];
    reverse_[k] = rr < 0 ? -1 : run_out_[std::size_t(rr)];
  }
  return out_;
}

}  // namespace lbfea::fluid
