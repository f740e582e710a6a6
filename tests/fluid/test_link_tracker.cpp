// The incremental link search (LinkTracker, issue 14) against the from-scratch one
// (find_cut_links) over long moving runs: every step, every cut link, its crossing q, its
// barycentrics and its triangle must be identical (exact equality: the tracker promises the same
// arithmetic, not an approximation), and the reverse-link index and far node must match a search of
// the result.
// The surfaces translate, rotate and deform at up to 0.05 lattice spacings per step (several times
// a suspension's speeds, so the skin is crossed and the list rebuilt many times), straddle a
// periodic face, approach a bounded one, and start with vertices exactly on lattice nodes (q = 0
// and q = 1 links, links through edges and vertices).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "../common/icosphere.hpp"
#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/link/link_finder.hpp"
#include "fluid_lbm/link/link_tracker.hpp"

using namespace lbfea::fluid;

namespace {

/// The surface at step n: the icosphere about c, stretched into a wobbling ellipsoid, turned about
/// a tilted axis and carried along `drift`.
std::vector<double> moved(const lbfea::test::TestMesh& m, std::array<double, 3> c, int n,
                          std::array<double, 3> drift, double spin, double wobble) {
  std::vector<double> x(m.xyz.size());
  const double ang = spin * n, ca = std::cos(ang), sa = std::sin(ang);
  const double sx = 1.0 + wobble * std::sin(0.05 * n), sy = 1.0 / sx;
  for (std::size_t k = 0; k < x.size(); k += 3) {
    double p[3] = {m.xyz[k] - c[0], m.xyz[k + 1] - c[1], m.xyz[k + 2] - c[2]};
    p[0] *= sx;
    p[1] *= sy;
    // Rotation about z, then a tilt about x by a fixed angle (the axis is not a lattice axis).
    const double rx = ca * p[0] - sa * p[1], ry = sa * p[0] + ca * p[1], rz = p[2];
    const double t = 0.3, ry2 = std::cos(t) * ry - std::sin(t) * rz,
                 rz2 = std::sin(t) * ry + std::cos(t) * rz;
    x[k] = c[0] + rx + drift[0] * n;
    x[k + 1] = c[1] + ry2 + drift[1] * n;
    x[k + 2] = c[2] + rz2 + drift[2] * n;
  }
  return x;
}

void expect_same(const std::vector<LinkCut>& a, const std::vector<LinkCut>& b, int step) {
  ASSERT_EQ(a.size(), b.size()) << "step " << step;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].node, b[k].node) << "step " << step << " link " << k;
    ASSERT_EQ(a[k].dir, b[k].dir) << "step " << step << " link " << k;
    ASSERT_EQ(a[k].triangle, b[k].triangle) << "step " << step << " link " << k;
    ASSERT_EQ(a[k].q, b[k].q) << "step " << step << " link " << k;
    ASSERT_EQ(a[k].b1, b[k].b1) << "step " << step << " link " << k;
    ASSERT_EQ(a[k].b2, b[k].b2) << "step " << step << " link " << k;
  }
}

void expect_reverse(const LatticeExtent& L, const std::vector<LinkCut>& cuts,
                    const std::vector<std::int32_t>& reverse, const std::vector<std::int64_t>& far,
                    int step) {
  ASSERT_EQ(reverse.size(), cuts.size());
  ASSERT_EQ(far.size(), cuts.size());
  const int n[3] = {L.nx, L.ny, L.nz};
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const std::int64_t node = cuts[k].node;
    int x[3] = {int(node % L.nx), int((node / L.nx) % L.ny),
                int(node / (std::int64_t(L.nx) * L.ny))};
    bool on = true;
    for (int a = 0; a < 3; ++a) {
      x[a] += d3q19::c[cuts[k].dir][a];
      if (L.periodic[a])
        x[a] = (x[a] % n[a] + n[a]) % n[a];
      else
        on = on && x[a] >= 0 && x[a] < n[a];
    }
    ASSERT_EQ(far[k], on ? L.index(x[0], x[1], x[2]) : -1) << "step " << step << " link " << k;
    std::int32_t want = -1;
    if (on) {
      const LinkCut key{L.index(x[0], x[1], x[2]), d3q19::opposite(cuts[k].dir), 0, 0, 0, 0};
      const auto it =
          std::lower_bound(cuts.begin(), cuts.end(), key, [](const LinkCut& l, const LinkCut& r) {
            return l.node != r.node ? l.node < r.node : l.dir < r.dir;
          });
      if (it != cuts.end() && it->node == key.node && it->dir == key.dir)
        want = std::int32_t(it - cuts.begin());
    }
    ASSERT_EQ(reverse[k], want) << "step " << step << " link " << k;
  }
}

struct Run {
  LatticeExtent lattice;
  std::array<double, 3> centre, drift;
  double radius, spin, wobble;
  LinkSide side;
};

/// `skin`: the first list's; the tracker adapts it (LinkTracker::kStepsPerList), so both the skin
/// rule and its adaptation are compared.
void run_and_compare(const Run& r, int steps, double skin) {
  const auto mesh = lbfea::test::icosphere(3, r.radius, r.centre);
  LinkTracker tracker(skin);
  for (int n = 0; n < steps; ++n) {
    const std::vector<double> x = moved(mesh, r.centre, n, r.drift, r.spin, r.wobble);
    const SurfaceView s{x, mesh.tri};
    const std::vector<LinkCut> scratch = find_cut_links(r.lattice, s, r.side);
    const std::vector<LinkCut>& tracked = tracker.find(r.lattice, s, r.side);
    expect_same(scratch, tracked, n);
    expect_reverse(r.lattice, tracked, tracker.reverse(), tracker.far(), n);
    if (::testing::Test::HasFatalFailure()) return;
  }
  // The point of the tracker: far fewer searches than steps, yet more than one (the skin was
  // crossed, so the rebuild path is compared too).
  EXPECT_GT(tracker.rebuilds(), 2);
  EXPECT_LT(tracker.rebuilds(), steps / 2);
}

}  // namespace

TEST(LinkTracker, SameLinksAsTheFromScratchSearchOverAMovingRun) {
  // Centre and radius on lattice nodes: the icosphere's 12 base vertices at step 0 sit on nodes.
  const LatticeExtent periodic{32, 28, 30, {true, true, true}};
  run_and_compare({periodic, {16, 14, 15}, {0.013, -0.007, 0.004}, 6.0, 0.004, 0.1, LinkSide::Both},
                  300, 0.15);
}

TEST(LinkTracker, SameLinksAcrossAPeriodicFaceAndNearAWall) {
  // x periodic with the surface straddling x = 0 as it drifts; y bounded, the surface coming
  // within a spacing of y = 0 (links whose far end is off the lattice are dropped by both).
  const LatticeExtent box{24, 20, 22, {true, false, true}};
  run_and_compare(
      {box, {2.3, 7.2, 11.0}, {-0.021, -0.006, 0.011}, 5.5, -0.006, 0.15, LinkSide::Both}, 250,
      0.2);
}

TEST(LinkTracker, SameEnteringLinksForASolidParticle) {
  const LatticeExtent periodic{28, 28, 28, {true, true, true}};
  run_and_compare(
      {periodic, {13.5, 14.25, 14.0}, {0.03, 0.02, -0.05}, 7.0, 0.01, 0.0, LinkSide::Entering}, 200,
      0.3);
}

TEST(LinkTracker, EnclosedNodesListMatchesTheFlagMarking) {
  // enclosed_nodes (no flag array, so particles can be treated in parallel) against mark_enclosed,
  // including a surface straddling a periodic face (the list must come out sorted).
  const LatticeExtent L{24, 24, 24, {true, true, true}};
  for (auto c : {std::array<double, 3>{12, 12, 12}, std::array<double, 3>{1.3, 12.71, 22.5}}) {
    const auto m = lbfea::test::icosphere(3, 7.0, c);
    const SurfaceView s{m.xyz, m.tri};
    std::vector<std::uint8_t> flags(24 * 24 * 24, 0);
    const std::int64_t marked = mark_enclosed(L, s, flags, 1);
    std::vector<std::int64_t> want;
    for (std::int64_t k = 0; k < std::int64_t(flags.size()); ++k)
      if (flags[std::size_t(k)]) want.push_back(k);
    EXPECT_EQ(std::int64_t(want.size()), marked);
    EXPECT_EQ(enclosed_nodes(L, s), want);
  }
}

TEST(LinkTracker, RefusesASkinOutsideItsRange) {
  EXPECT_THROW(LinkTracker(0.0), std::invalid_argument);
  EXPECT_THROW(LinkTracker(1.0), std::invalid_argument);
}
