// Particles across Lees-Edwards faces, seen from the fluid (paper 2.6, fluid_lbm/particle/
// shear_images.hpp): a surface near a y face is also seen from the other side as its image,
// displaced by the faces' offset Delta(t) and moving gammadot ny faster or slower.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <omp.h>

#include "fluid_lbm/analytic/analytic.hpp"
#include "fluid_lbm/boundary/lees_edwards.hpp"
#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/particle/icosphere.hpp"
#include "fluid_lbm/particle/particle_boundary.hpp"

using namespace lbfea::fluid;

namespace {

FluidParams sheared_box(int nx, int ny, int nz, double gammadot, double tau = 0.8) {
  FluidParams p;
  p.grid = Grid(nx, ny, nz);
  p.tau = tau;
  p.faces.at(1, 0).kind = FaceKind::LeesEdwards;
  p.faces.at(1, 1).kind = FaceKind::LeesEdwards;
  p.faces.lees_edwards_velocity = gammadot * ny;
  return p;
}

/// A sphere moving rigidly at `v` (every node), as a surface.
struct MovingSphere {
  TriangleMesh mesh;
  std::vector<double> vel;
  MovingSphere(double r, std::array<double, 3> c, std::array<double, 3> v)
      : mesh(icosphere(3, r, c)) {
    for (std::size_t j = 0; j < mesh.node_count(); ++j)
      for (int a = 0; a < 3; ++a) vel.push_back(v[std::size_t(a)]);
  }
  SurfaceState state() const { return {mesh.xyz, vel, mesh.triangles}; }
};

struct Key {
  std::int64_t node;
  int dir;
  bool operator<(const Key& o) const { return node != o.node ? node < o.node : dir < o.dir; }
};

}  // namespace

// The union of a surface and its images does not depend on which copy is the particle: a sphere
// straddling y_high and the same sphere moved to its image straddling y_low (x - Delta, y - ny)
// cut the same links, with the same crossings (to the round-off of the shift), the same
// triangles, and enclose the same nodes; each one's links reach across the face from both sides.
TEST(ShearImages, ASurfaceAndItsImageCutTheSameLinks) {
  const int nx = 20, ny = 16, nz = 14;
  const double gammadot = 1.7e-3;  // U = 0.0272: Delta = 37 U = 1.0064, not a whole spacing
  for (const ParticleKind kind : {ParticleKind::Membrane, ParticleKind::Solid}) {
    const std::array<double, 3> at{9.37, 15.2, 7.11};
    const double delta = lees_edwards_offset(gammadot * ny, 37, nx);
    const std::array<double, 3> image{at[0] - delta, at[1] - ny, at[2]};
    std::vector<LinkCut> cuts[2];
    std::vector<std::int64_t> enclosed[2];
    int across[2] = {0, 0};
    for (int which = 0; which < 2; ++which) {
      auto solver = FluidSolver::create(sheared_box(nx, ny, nz, gammadot), Precision::Double);
      solver->advance(37);
      ParticleBoundary boundary(solver->params(), {ParticleSpec{kind}});
      const MovingSphere sphere(4.2, which == 0 ? at : image, {0.0, 0.0, 0.0});
      boundary.update(*solver, {sphere.state()});
      const auto c = boundary.cuts(0);
      cuts[which].assign(c.begin(), c.end());
      enclosed[which] = boundary.enclosed(0);
      for (const LinkCut& l : cuts[which]) {
        const int y = int((l.node / nx) % ny), cy = d3q19::c[l.dir][1];
        if ((y == ny - 1 && cy == 1) || (y == 0 && cy == -1)) ++across[which];
      }
    }
    ASSERT_EQ(cuts[0].size(), cuts[1].size());
    ASSERT_GT(cuts[0].size(), 300u);
    EXPECT_GT(across[0], 10);
    EXPECT_EQ(across[0], across[1]);
    EXPECT_EQ(enclosed[0], enclosed[1]);
    double worst = 0.0;
    for (std::size_t k = 0; k < cuts[0].size(); ++k) {
      const LinkCut &a = cuts[0][k], &b = cuts[1][k];
      ASSERT_EQ(a.node, b.node);
      ASSERT_EQ(a.dir, b.dir);
      EXPECT_EQ(a.triangle, b.triangle);
      worst = std::max({worst, std::abs(a.q - b.q), std::abs(a.b1 - b.b1), std::abs(a.b2 - b.b2)});
    }
    // Coordinates of size 20 shifted by Delta ~ 1 and by ny: a few ulps of 20 (4e-15) each.
    EXPECT_LT(worst, 1e-12);
  }
}

namespace {

/// A membrane sphere of radius 5 centred at `at`, moving rigidly at `v` (its nodes moved every
/// step, its links found again every step), in the sheared box `p` started from the uniform shear;
/// `steps` steps. With `check` > 0 the mass correction of a coupled run's checks
/// (ParticleBoundary::correct_shear_face_mass) every `check` steps. Gives the fluid's mass change
/// relative to what the links' bookkeeping expects (ParticleBoundary::expected_mass), over the
/// initial mass, the corrections' sum, and the links through a face at the start.
struct MembraneRun {
  double defect = 0.0;     ///< (mass - expected) / m0 at the end
  double corrected = 0.0;  ///< sum of the corrections / m0
  double links = 0.0;      ///< (expected - m0) / m0: the links' moving-wall terms
  int across = 0;
  std::vector<std::byte> state;
};
MembraneRun run_membrane(const FluidParams& p, std::array<double, 3> at, std::array<double, 3> v,
                         int steps, int check = 0) {
  auto solver = FluidSolver::create(p, Precision::Double);
  const Grid& g = p.grid;
  const double U = p.faces.lees_edwards_velocity;
  solver->initialize([&](int, int y, int) {
    NodeState n;
    n.u = {U * ((y + 0.5) / g.ny - 0.5), 0.0, 0.0};
    return n;
  });
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane}});
  MovingSphere sphere(5.0, at, v);
  boundary.update(*solver, {sphere.state()});
  MembraneRun run;
  for (const LinkCut& l : boundary.cuts(0)) {
    const int y = int((l.node / g.nx) % g.ny), cy = d3q19::c[l.dir][1];
    if ((y == g.ny - 1 && cy == 1) || (y == 0 && cy == -1)) ++run.across;
  }
  const double m0 = solver->diagnose().mass;
  for (int s = 0; s < steps; ++s) {
    boundary.update(*solver, {sphere.state()});
    solver->advance(1);
    boundary.stepped();
    for (std::size_t k = 0; k < sphere.mesh.xyz.size(); ++k) sphere.mesh.xyz[k] += sphere.vel[k];
    if (check > 0 && (s + 1) % check == 0)
      boundary.correct_shear_face_mass(*solver, solver->diagnose().mass, m0);
  }
  const Diagnostics d = solver->diagnose();
  EXPECT_TRUE(d.finite);
  run.defect = (d.mass - boundary.expected_mass(m0)) / m0;
  run.corrected = boundary.mass_corrected() / m0;
  run.links = (boundary.expected_mass(m0) - m0) / m0;
  solver->save(run.state);
  return run;
}

}  // namespace

// What a membrane straddling the face does to the fluid's mass, and its correction. The faces
// interpolate the populations that cross at the offset Delta, and next to the surface the stencil
// takes some from its other side (the links through the face bounce back populations the
// interpolation also carries across, and overwrite some it delivers): the mass drifts off the
// books. Three spheres, 2000 steps: at rest in the middle (no link through a face), at rest across
// y_high, and across it moving with the shear at its centre (its links change every step).
//  * Uncorrected: the one in the middle keeps its mass to round-off; across the face the drift
//    measured 2.0e-5 (at rest) and 6.7e-6 (moving) of the mass. Bound 1e-4: five times the worst
//    measured, so that a defect several times the interpolation's own fails while that one
//    passes.
//  * Corrected every 100 steps, as a coupled run's checks do: off the books by round-off (1e-12
//    relative over 9216 nodes), the corrections summing to the uncorrected drift within 10 % (the
//    correction hardly changes the flow), and none at all for the sphere in the middle.
// A scheme that balanced each cut row of the faces instead (exact to round-off here) changed a
// capsule's Taylor deformation across the face from 0.0966 to 0.062 or 0.235, by which of the
// links' terms it balanced: moving mass along a whole row moves it across the membrane.
TEST(ShearImages, MassWithAMembraneAcrossTheFace) {
  const int nx = 24, ny = 24, nz = 16;
  const double gammadot = 1e-3;
  const FluidParams p = sheared_box(nx, ny, nz, gammadot);
  struct Case {
    std::array<double, 3> at, v;
  };
  const double u_top = gammadot * (23.6 - 0.5 * ny);
  for (const Case& c :
       {Case{{11.3, 12.0, 8.2}, {0.0, 0.0, 0.0}}, Case{{11.3, 23.6, 8.2}, {0.0, 0.0, 0.0}},
        Case{{11.3, 23.6, 8.2}, {u_top, -1e-3, 2e-4}}}) {
    const MembraneRun free = run_membrane(p, c.at, c.v, 2000);
    const MembraneRun fixed = run_membrane(p, c.at, c.v, 2000, 100);
    std::printf(
        "centre y %.1f, velocity (%.4f, %.4f, %.4f): %d links through a face; uncorrected mass "
        "change less the links' terms %.3e; corrected %.3e, corrections %.3e; the links' terms "
        "%.3e (relative)\n",
        c.at[1], c.v[0], c.v[1], c.v[2], free.across, free.defect, fixed.defect, fixed.corrected,
        free.links);
    EXPECT_LT(std::abs(fixed.defect), 1e-12);
    if (c.at[1] > 20.0) {
      EXPECT_GT(free.across, 20);
      EXPECT_GT(std::abs(free.defect), 1e-9);  // the drift is there to correct
      EXPECT_LT(std::abs(free.defect), 1e-4);
      EXPECT_NEAR(-fixed.corrected, free.defect, 0.1 * std::abs(free.defect));
    } else {
      EXPECT_LT(std::abs(free.defect), 1e-12);
      EXPECT_EQ(fixed.corrected, 0.0);
    }
  }
}

// Images and links through the faces on all threads: a box above the solver's parallel threshold
// (kParallelNodes = 16384) with a moving membrane across y_high and the mass correction every 20
// steps gives the same populations on 1 and 2 threads.
TEST(ShearImages, BitIdenticalForOneAndTwoThreadsWithASurfaceAcrossTheFace) {
  const FluidParams p = sheared_box(32, 32, 18, 1.3e-3);
  std::vector<std::byte> state[2];
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const MembraneRun run = run_membrane(p, {15.3, 31.2, 9.1}, {0.02, -5e-3, 1e-3}, 60, 20);
    EXPECT_GT(run.across, 20);
    state[threads - 1] = run.state;
  }
  omp_set_num_threads(saved);
  EXPECT_TRUE(state[0] == state[1]);
}

// A solid's interior nodes are not fluid: through a face they must not be sent across. A rigid
// sphere across y_high, its interior nodes (the real sphere's in the top layers, its image's in
// the bottom ones) set once to the rest state and once to absurd populations (density 5): after a
// step every fluid node (mask 0) holds the same, to round-off, although the interpolation's
// stencil of the bottom layer's nodes next to the image reaches the interior of the real sphere.
// (Without the fill of LeesEdwardsFaces::set_mask they differed by 0.19.)
TEST(ShearImages, ASolidsInteriorIsNotSentAcrossTheFace) {
  const int nx = 24, ny = 24, nz = 16;
  const FluidParams p = sheared_box(nx, ny, nz, 1e-3);
  std::vector<double> rho[2];
  std::vector<std::uint8_t> mask;
  for (int run = 0; run < 2; ++run) {
    auto solver = FluidSolver::create(p, Precision::Double);
    solver->advance(37);  // Delta = 37 U = 0.888: the stencil straddles nodes
    ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Solid}});
    const MovingSphere sphere(5.0, {11.3, 23.4, 8.2}, {0.0, 0.0, 0.0});
    boundary.update(*solver, {sphere.state()});
    int in_bottom = 0;
    for (std::int64_t k : boundary.enclosed(0)) {
      const int x = int(k % nx), y = int((k / nx) % ny), z = int(k / (std::int64_t(nx) * ny));
      in_bottom += y == 0 ? 1 : 0;
      solver->set_node_state(x, y, z, NodeState{run == 0 ? 1.0 : 5.0, {0.0, 0.0, 0.0}});
    }
    EXPECT_GT(in_bottom, 10);  // the image's interior in the bottom layer, the real one's on top
    solver->advance(1);
    std::vector<double> u;
    solver->macroscopic(rho[run], u);
    mask = boundary.solid_mask();
  }
  double worst = 0.0;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k] == 0) worst = std::max(worst, std::abs(rho[1][k] - rho[0][k]));
  EXPECT_LT(worst, 1e-14);
}

// A membrane across y_high: the faces' interpolation does not carry its inside out where the
// surface passes between the stencil's nodes (LeesEdwardsFaces::set_barriers, set_inside). The
// inside is set once to the rest state and once to density 5; after a step no node outside the
// membrane may differ (to round-off). Measured: 116 outside nodes of the face layers differed (by
// up to 0.19) with the plain stencil, 6 when the fallback took the nearer node instead of the one
// on the destination's side, 0 now.
TEST(ShearImages, AMembranesInsideIsNotInterpolatedOutThroughTheFace) {
  const int nx = 24, ny = 24, nz = 16;
  const FluidParams p = sheared_box(nx, ny, nz, 1e-3);
  std::vector<double> rho[2];
  std::vector<std::uint8_t> inside(std::size_t(nx) * ny * nz, 0);
  for (int run = 0; run < 2; ++run) {
    auto solver = FluidSolver::create(p, Precision::Double);
    solver->advance(37);
    ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane}});
    const MovingSphere sphere(5.0, {11.3, 23.4, 8.2}, {0.0, 0.0, 0.0});
    boundary.update(*solver, {sphere.state()});
    for (std::int64_t k : boundary.enclosed(0)) {
      inside[std::size_t(k)] = 1;
      const int x = int(k % nx), y = int((k / nx) % ny), z = int(k / (std::int64_t(nx) * ny));
      solver->set_node_state(x, y, z, NodeState{run == 0 ? 1.0 : 5.0, {0.0, 0.0, 0.0}});
    }
    solver->advance(1);
    std::vector<double> u;
    solver->macroscopic(rho[run], u);
  }
  int differ = 0, face = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < inside.size(); ++k) {
    if (inside[k] != 0) continue;
    const double d = std::abs(rho[1][k] - rho[0][k]);
    if (d > 1e-14) {
      ++differ;
      const int y = int((k / nx) % ny);
      face += (y == 0 || y == ny - 1) ? 1 : 0;
    }
    worst = std::max(worst, d);
  }
  std::printf("outside nodes that differ: %d (%d in the face layers), worst %.3e\n", differ, face,
              worst);
  EXPECT_EQ(differ, 0);
  EXPECT_LT(worst, 1e-14);
}
