#include "fluid_lbm/link/link_finder.hpp"

#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/link/detail/crossing.hpp"

#include <algorithm>
#include <cmath>

namespace lbfea::fluid {

using namespace link_detail;

std::vector<LinkCut> find_cut_links(const LatticeExtent& L, const SurfaceView& s, LinkSide side) {
  std::vector<LinkCut> cuts;
  const std::int64_t triangles = static_cast<std::int64_t>(s.triangle_count());
  for (std::int64_t t = 0; t < triangles; ++t) {
    const FamilyTest::Triangle tri(vertex(s, s.triangles[3 * t]), vertex(s, s.triangles[3 * t + 1]),
                                   vertex(s, s.triangles[3 * t + 2]));
    for (int i = 1; i <= d3q19::kPairs; ++i) {
      // One lattice-line family (e_i and its opposite) at a time: a crossing at p + t e_i,
      // t in [0, 1], is the link from p along e_i (q = t, if t > 0) and the link from p + e_i back
      // along -e_i (q = 1 - t, if t < 1), so the two links of a cut lattice link are decided by one
      // test and always come as a pair. The Moller-Trumbore quantities do not depend on p; p runs
      // over the starts whose segment can reach the triangle's box and plane.
      const FamilyTest f(tri, i, side);
      if (f.parallel) continue;
      const int o = d3q19::opposite(i);
      for (int z = f.lo[2]; z <= f.hi[2]; ++z) {
        for (int y = f.lo[1]; y <= f.hi[1]; ++y) {
          int x0, x1;
          f.row_range(y, z, x0, x1);
          for (int x = x0; x <= x1; ++x) {
            double q, b1, b2;
            bool forward, reverse;
            if (!f.cross_at(x, y, z, q, b1, b2, forward, reverse)) continue;
            // Both ends must be on the lattice (a wall face ends the link otherwise; across a
            // Lees-Edwards face the link from the end on the lattice is kept).
            SegmentLinks ends;
            if (!segment_links(L, x, y, z, i, ends)) continue;
            if (forward && ends.forward)
              cuts.push_back({ends.from, i, static_cast<std::int32_t>(t), q, b1, b2});
            if (reverse && ends.reverse)
              cuts.push_back({ends.to, o, static_cast<std::int32_t>(t), 1.0 - q, b1, b2});
          }
        }
      }
    }
  }
  // Each link once, with its nearest crossing; ties broken by triangle id so the result does not
  // depend on the order triangles were visited.
  std::sort(cuts.begin(), cuts.end(), [](const LinkCut& l, const LinkCut& r) {
    const std::int64_t kl = l.node * 32 + l.dir, kr = r.node * 32 + r.dir;
    if (kl != kr) return kl < kr;
    if (l.q != r.q) return l.q < r.q;
    return l.triangle < r.triangle;
  });
  auto last = std::unique(cuts.begin(), cuts.end(), [](const LinkCut& l, const LinkCut& r) {
    return l.node == r.node && l.dir == r.dir;
  });
  cuts.erase(last, cuts.end());
  return cuts;
}

namespace {

struct P2 {
  double y, z;
};
bool lex_less(P2 a, P2 b) {
  return a.y < b.y || (a.y == b.y && a.z < b.z);
}

/// Edge function of p->q at point t, exactly antisymmetric in (p, q): computed in a canonical
/// vertex order so two triangles sharing an edge see bit-identical magnitudes.
double edge(P2 p, P2 q, P2 t) {
  bool flip = lex_less(q, p);
  P2 lo = flip ? q : p, hi = flip ? p : q;
  double e = (hi.y - lo.y) * (t.z - lo.z) - (hi.z - lo.z) * (t.y - lo.y);
  return flip ? -e : e;
}

/// Top-left fill rule for a counter-clockwise triangle: a point on edge p->q belongs to the
/// triangle only for one of the two directions of every edge.
bool owns_boundary(P2 p, P2 q) {
  double dy = q.y - p.y, dz = q.z - p.z;
  return dz > 0 || (dz == 0 && dy < 0);
}

bool covers(P2 p, P2 q, P2 t) {
  double e = edge(p, q, t);
  return e > 0 || (e == 0 && owns_boundary(p, q));
}

}  // namespace

namespace {

/// Crossings of the lattice lines (y, z integer, along +x; unwrapped) with the surface, sorted by
/// (z, y, x), counted with the top-left rule in the (y, z) projection.
struct Crossing {
  std::int64_t y, z;
  double x;
};

std::vector<Crossing> line_crossings(const SurfaceView& s) {
  std::vector<Crossing> hits;
  for (std::size_t t = 0; t < s.triangle_count(); ++t) {
    V3 a = vertex(s, s.triangles[3 * t]), b = vertex(s, s.triangles[3 * t + 1]),
       c = vertex(s, s.triangles[3 * t + 2]);
    P2 pa{a.y, a.z}, pb{b.y, b.z}, pc{c.y, c.z};
    double area = edge(pa, pb, pc);
    if (area == 0) continue;  // seen edge-on from +x: no line crosses its interior
    if (area < 0) std::swap(pb, pc);
    const V3 nrm = cross(sub(b, a), sub(c, a));
    const int y0 = static_cast<int>(std::ceil(std::min({a.y, b.y, c.y})));
    const int y1 = static_cast<int>(std::floor(std::max({a.y, b.y, c.y})));
    const int z0 = static_cast<int>(std::ceil(std::min({a.z, b.z, c.z})));
    const int z1 = static_cast<int>(std::floor(std::max({a.z, b.z, c.z})));
    for (int z = z0; z <= z1; ++z) {
      for (int y = y0; y <= y1; ++y) {
        P2 t2{double(y), double(z)};
        if (!(covers(pa, pb, t2) && covers(pb, pc, t2) && covers(pc, pa, t2))) continue;
        double x = a.x - (nrm.y * (y - a.y) + nrm.z * (z - a.z)) / nrm.x;
        hits.push_back({y, z, x});
      }
    }
  }
  std::sort(hits.begin(), hits.end(), [](const Crossing& l, const Crossing& r) {
    if (l.z != r.z) return l.z < r.z;
    if (l.y != r.y) return l.y < r.y;
    return l.x < r.x;
  });
  return hits;
}

/// Calls visit(node) for every enclosed node: pairs of crossings on a line bound the enclosed
/// stretches (an odd count means an open surface: the last crossing is ignored rather than
/// flooding the rest of the line).
template <class Visit>
void for_each_enclosed(const LatticeExtent& L, const std::vector<Crossing>& hits, Visit visit) {
  for (std::size_t i = 0; i < hits.size();) {
    std::size_t j = i;
    while (j < hits.size() && hits[j].y == hits[i].y && hits[j].z == hits[i].z) ++j;
    int wy = static_cast<int>(hits[i].y), wz = static_cast<int>(hits[i].z);
    bool line_ok = wrap(wy, L.ny, L.periodic[1]) && wrap(wz, L.nz, L.periodic[2]);
    for (std::size_t k = i; line_ok && k + 1 < j; k += 2) {
      const double xin = hits[k].x, xout = hits[k + 1].x;
      for (int x = static_cast<int>(std::floor(xin)) + 1; x < xout; ++x) {
        int wx = x;
        if (!wrap(wx, L.nx, L.periodic[0])) continue;
        visit(L.index(wx, wy, wz));
      }
    }
    i = j;
  }
}

}  // namespace

std::int64_t mark_enclosed(const LatticeExtent& L, const SurfaceView& s,
                           std::vector<std::uint8_t>& flags, std::uint8_t value) {
  std::int64_t marked = 0;
  for_each_enclosed(L, line_crossings(s), [&](std::int64_t k) {
    std::uint8_t& f = flags[std::size_t(k)];
    if (f != value) {
      f = value;
      ++marked;
    }
  });
  return marked;
}

std::vector<std::int64_t> enclosed_nodes(const LatticeExtent& L, const SurfaceView& s) {
  std::vector<std::int64_t> nodes;
  for_each_enclosed(L, line_crossings(s), [&](std::int64_t k) { nodes.push_back(k); });
  // Lines come in (z, y) order and x grows along each, so the list is sorted unless the surface
  // straddles a periodic face.
  if (!std::is_sorted(nodes.begin(), nodes.end())) std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

}  // namespace lbfea::fluid
