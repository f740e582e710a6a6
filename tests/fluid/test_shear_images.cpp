// Particles across Lees-Edwards faces, seen from the fluid (paper 2.6, fluid_lbm/particle/
// shear_images.hpp): a surface near a y face is also seen from the other side as its image,
// displaced by the faces' offset Delta(t) and moving gammadot ny faster or slower.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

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

// A membrane straddling the face in a sheared box: what it does to the fluid's mass. The same
// sphere, at rest in the box's frame, is put once in the middle of the box and once across y_high;
// the fluid starts from rest and the faces shear it.
TEST(ShearImages, MassWithAMembraneAcrossTheFace) {
  const int nx = 24, ny = 24, nz = 16;
  const double gammadot = 1e-3;
  for (const double yc : {12.0, 23.6}) {
    auto solver = FluidSolver::create(sheared_box(nx, ny, nz, gammadot), Precision::Double);
    ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane}});
    const MovingSphere sphere(5.0, {11.3, yc, 8.2}, {0.0, 0.0, 0.0});
    boundary.update(*solver, {sphere.state()});
    const double m0 = solver->diagnose().mass;
    for (int s = 0; s < 2000; ++s) {
      boundary.update(*solver, {sphere.state()});
      solver->advance(1);
      boundary.stepped();
    }
    const Diagnostics d = solver->diagnose();
    std::printf("yc %.1f: mass change %.3e (relative), expected by links %.3e\n", yc,
                (d.mass - m0) / m0, (boundary.expected_mass(m0) - m0) / m0);
    EXPECT_TRUE(d.finite);
  }
}
