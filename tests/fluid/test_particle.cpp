// Moving particle boundaries in the fluid (paper sections 2.1, 2.3-2.4): momentum exchange,
// mass bookkeeping of solid particles that move, membranes with fluid on both sides, and the
// spreading of link forces to surface nodes. Small periodic boxes, a few hundred steps each.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include <map>

#include <omp.h>

#include "coupling_protocol/errors/errors.hpp"
#include "fluid_lbm/coupled/contact_guard.hpp"
#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/particle/icosphere.hpp"
#include "fluid_lbm/particle/particle_boundary.hpp"
#include "fluid_lbm/particle/prescribed_particle.hpp"

using namespace lbfea::fluid;

namespace {

FluidParams periodic_box(int n, double tau, std::array<double, 3> g = {0.0, 0.0, 0.0}) {
  FluidParams p;
  p.grid = Grid(n, n, n);
  p.tau = tau;
  p.body_force = g;
  return p;
}

/// A surface whose nodes do not move but carry velocities: a sphere spinning in place at omega,
/// so the links stay fixed while u_b is not zero.
struct Spinning {
  TriangleMesh mesh;
  std::vector<double> vel;
  Spinning(int level, double r, std::array<double, 3> c, std::array<double, 3> w)
      : mesh(icosphere(level, r, c)) {
    for (std::size_t j = 0; j < mesh.node_count(); ++j) {
      const double x[3] = {mesh.xyz[3 * j] - c[0], mesh.xyz[3 * j + 1] - c[1],
                           mesh.xyz[3 * j + 2] - c[2]};
      vel.push_back(w[1] * x[2] - w[2] * x[1]);
      vel.push_back(w[2] * x[0] - w[0] * x[2]);
      vel.push_back(w[0] * x[1] - w[1] * x[0]);
    }
  }
  SurfaceState state() const { return {mesh.xyz, vel, mesh.triangles}; }
};

std::array<double, 3> sum_force(const ParticleBoundary& b, const FluidSolver& s, std::size_t p) {
  return b.load(s, p, {0.0, 0.0, 0.0}).force;
}

}  // namespace

TEST(ParticleBoundary, LinkForcesEqualTheMomentumTheFluidLoses) {
  // Guards (2.13)'s momentum exchange and its sign: each step the fluid's momentum changes by the
  // body force on its nodes minus the force it puts on the particle, to round-off (the identity is
  // exact for link bounce-back; the spinning surface makes the u_b term of (2.14) count).
  const std::array<double, 3> g{2e-6, -1e-6, 5e-7};
  auto solver = FluidSolver::create(periodic_box(16, 0.9, g), Precision::Double);
  Spinning sphere(3, 4.3, {8.2, 7.9, 8.4}, {0.0, 0.0, 0.004});
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Solid}});
  boundary.update(*solver, {sphere.state()});
  solver->initialize([](int, int, int) { return NodeState{1.0, {0.01, 0.0, -0.005}}; });
  const double fluid_nodes = 16.0 * 16 * 16 - double(boundary.enclosed(0).size());
  Diagnostics before = solver->diagnose();
  double worst = 0.0;
  for (int step = 0; step < 200; ++step) {
    solver->advance(1);
    const Diagnostics after = solver->diagnose();
    const auto F = sum_force(boundary, *solver, 0);
    for (int a = 0; a < 3; ++a) {
      const double residual = after.momentum[a] - before.momentum[a] - (fluid_nodes * g[a] - F[a]);
      worst = std::max(worst, std::abs(residual));
    }
    before = after;
  }
  // Round-off: ~4000 fluid nodes of momentum ~1e-2 summed in double (~1e-14 each).
  EXPECT_LT(worst, 1e-12);
  // And the particle does feel the flow (the test is not vacuous).
  EXPECT_GT(std::abs(sum_force(boundary, *solver, 0)[0]), 1e-4);
}

TEST(ParticleBoundary, MovingSolidSphereMassChangesOnlyByRefillAndCover) {
  // Guards the ALD bookkeeping: as a solid sphere translates, the fluid's mass changes exactly by
  // the mass of refilled nodes minus that of covered ones (the (2.14) terms of a translating closed
  // surface cancel line by line), and both are reported. Round-off tolerance.
  auto solver = FluidSolver::create(periodic_box(16, 0.8), Precision::Double);
  PrescribedParticle sphere(icosphere(2, 3.7, {8.0, 8.0, 8.0}), {8.0, 8.0, 8.0},
                            {0.02, 0.013, -0.007}, {0, 0, 0});
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Solid}});
  boundary.update(*solver, {sphere.at(0.0)});
  solver->initialize([](int, int, int) { return NodeState{}; });
  const double m0 = solver->diagnose().mass;
  std::int64_t covered = 0, uncovered = 0;
  for (int t = 0; t < 150; ++t) {
    if (t > 0) {
      const BoundaryUpdate u = boundary.update(*solver, {sphere.at(double(t))});
      covered += u.covered;
      uncovered += u.uncovered;
      EXPECT_EQ(u.unmatched, 0);
    }
    solver->advance(1);
  }
  EXPECT_GT(covered, 20);  // the sphere moved ~3.7 spacings: nodes were covered and uncovered
  EXPECT_GT(uncovered, 20);
  const double m1 = solver->diagnose().mass;
  EXPECT_NEAR(m1 - m0, boundary.mass_added() - boundary.mass_removed(), 1e-10 * m0);
  // Refill density is the neighbours' mean, near 1 in this slow flow: the two nearly balance.
  EXPECT_NEAR(boundary.mass_added() / double(uncovered), 1.0, 0.01);
}

TEST(ParticleBoundary, SurfaceThroughLatticeNodesStillConservesMass) {
  // Guards link consistency at degenerate positions: a sphere of integer radius centred on a node
  // has mesh vertices exactly on lattice nodes (the icosphere has vertices on the axes), where the
  // cast sees a link from one end (q = 1) but not from the other (q = 0). A link kept from one end
  // only would both bounce back and stream its population: mass would not be conserved. Solid and
  // membrane, body-force-driven flow, round-off tolerance.
  for (ParticleKind kind : {ParticleKind::Solid, ParticleKind::Membrane}) {
    auto solver = FluidSolver::create(periodic_box(16, 1.0, {1e-5, 0.0, 0.0}), Precision::Double);
    const std::array<double, 3> c{8.5, 8.5, 8.5};  // a node
    PrescribedParticle sphere(icosphere(3, 4.0, c), c, {0, 0, 0}, {0, 0, 0});
    ParticleBoundary boundary(solver->params(), {ParticleSpec{kind}});
    boundary.update(*solver, {sphere.at(0.0)});
    solver->initialize([](int, int, int) { return NodeState{}; });
    const double m0 = solver->diagnose().mass;
    solver->advance(300);
    EXPECT_NEAR(solver->diagnose().mass, m0, 1e-11 * m0)
        << (kind == ParticleKind::Solid ? "solid" : "membrane");
  }
}

TEST(ParticleBoundary, MembraneKeepsARaisedInteriorDensityAtRest) {
  // Guards that a membrane separates two fluids: interior denser (paper 3.1's inflation) and more
  // viscous (tau 2 inside, 0.8 outside), membrane held fixed, everything at rest. Both sides
  // bounce back from their own side, so the two uniform states stay as they are: no currents, and
  // the densities do not mix (round-off). A leak through any link would start a flow at once.
  auto solver = FluidSolver::create(periodic_box(18, 0.8), Precision::Double);
  const std::array<double, 3> c{9.1, 8.8, 9.3};
  TriangleMesh mesh = icosphere(3, 5.2, c);
  std::vector<double> vel(mesh.xyz.size(), 0.0);
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane, 2.0}});
  boundary.update(*solver, {SurfaceState{mesh.xyz, vel, mesh.triangles}});
  std::vector<std::uint8_t> in(18 * 18 * 18, 0);
  for (auto k : boundary.enclosed(0)) in[std::size_t(k)] = 1;
  solver->initialize([&](int x, int y, int z) {
    return NodeState{in[std::size_t(x + 18 * (y + 18 * z))] ? 1.01 : 1.0, {0, 0, 0}};
  });
  solver->advance(300);
  std::vector<double> rho, u;
  solver->macroscopic(rho, u);
  double umax = 0.0, drho = 0.0;
  for (std::size_t k = 0; k < rho.size(); ++k) {
    for (int a = 0; a < 3; ++a) umax = std::max(umax, std::abs(u[3 * k + a]));
    drho = std::max(drho, std::abs(rho[k] - (in[k] ? 1.01 : 1.0)));
  }
  EXPECT_LT(umax, 1e-14);
  EXPECT_LT(drho, 1e-14);
}

TEST(ParticleBoundary, MembraneInsideFlagsFollowTheSphere) {
  // Guards the inside/outside flags of a moving membrane: after moving, every node well inside the
  // sphere (closer to the centre than the mesh's inscribed radius) is flagged, none outside its
  // circumscribed radius is, and the count is within the shell between the two.
  auto solver = FluidSolver::create(periodic_box(20, 0.8), Precision::Double);
  const double R = 6.0;
  PrescribedParticle sphere(icosphere(3, R, {10.0, 10.0, 10.0}), {10.0, 10.0, 10.0},
                            {0.05, 0.0, 0.03}, {0, 0, 0.01});
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane, 1.5}});
  boundary.update(*solver, {sphere.at(0.0)});
  solver->initialize([](int, int, int) { return NodeState{}; });
  for (int t = 1; t <= 40; ++t) {
    boundary.update(*solver, {sphere.at(double(t))});
    solver->advance(1);
  }
  const auto c = sphere.centre(40.0);
  // Level 3 icosphere: the flattest facet's centre lies at R cos(theta), theta < 0.1 rad.
  const double inscribed = R * std::cos(0.1);
  std::vector<std::uint8_t> in(20 * 20 * 20, 0);
  for (auto k : boundary.enclosed(0)) in[std::size_t(k)] = 1;
  std::int64_t wrong = 0;
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 20; ++x) {
        const double d = std::sqrt(std::pow(x + 0.5 - c[0], 2) + std::pow(y + 0.5 - c[1], 2) +
                                   std::pow(z + 0.5 - c[2], 2));
        const bool flagged = in[std::size_t(x + 20 * (y + 20 * z))] != 0;
        if ((d < inscribed && !flagged) || (d > R && flagged)) ++wrong;
      }
  EXPECT_EQ(wrong, 0);
  const double n = double(boundary.enclosed(0).size());
  EXPECT_GT(n, 4.0 / 3.0 * std::numbers::pi * std::pow(inscribed - 0.9, 3));
  EXPECT_LT(n, 4.0 / 3.0 * std::numbers::pi * std::pow(R + 0.9, 3));
}

namespace {

/// Net force and outward normal force (summed over links at their crossing points) on a fixed
/// membrane sphere with rho_in inside and 1 outside, after one step from rest.
std::pair<std::array<double, 3>, double> pressure_load(double rho_in) {
  auto solver = FluidSolver::create(periodic_box(24, 0.8), Precision::Double);
  const std::array<double, 3> c{12.3, 11.8, 12.1};
  TriangleMesh mesh = icosphere(3, 8.0, c);
  std::vector<double> vel(mesh.xyz.size(), 0.0);
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Membrane}});
  const SurfaceState s{mesh.xyz, vel, mesh.triangles};
  boundary.update(*solver, {s});
  std::vector<std::uint8_t> in(24 * 24 * 24, 0);
  for (auto k : boundary.enclosed(0)) in[std::size_t(k)] = 1;
  solver->initialize([&](int x, int y, int z) {
    return NodeState{in[std::size_t(x + 24 * (y + 24 * z))] ? rho_in : 1.0, {}};
  });
  solver->advance(1);
  const std::vector<double>& m = solver->link_momentum();
  const auto cuts = boundary.cuts(0);
  double radial = 0.0;
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const LinkCut& cut = cuts[k];
    const auto& e = d3q19::c[cut.dir];
    const int x = int(cut.node % 24), y = int(cut.node / 24 % 24), z = int(cut.node / 576);
    const double r[3] = {x + 0.5 + cut.q * e[0] - c[0], y + 0.5 + cut.q * e[1] - c[1],
                         z + 0.5 + cut.q * e[2] - c[2]};
    const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    radial += m[k] * (e[0] * r[0] + e[1] * r[1] + e[2] * r[2]) / len;
  }
  return {boundary.load(*solver, 0, c).force, radial};
}

}  // namespace

TEST(ParticleBoundary, InteriorPressureGivesNoNetForceAndPushesOutwardByPressureTimesArea) {
  // Guards the link forces of a membrane under a pressure jump (paper 3.1's inflation, membrane
  // held fixed, R = 8). (a) The net force of a uniform pressure on a closed surface is zero, to
  // round-off: links pair up along every lattice line. (b) The outward force the jump adds is
  // Delta p x area, Delta p = c_s^2 (rho_in - 1): the links of each direction sample the sphere at
  // the lattice's line density; over R = 8 that sampling is good to ~1 % (tolerance 2 %).
  // (c) Equal densities on both sides push nothing outward (the reference pressure is left out of
  // the link force; with it, the few unpaired links grazing the sphere would push ~6e-4 p0 x area).
  const double rho_in = 1.003, area = 4.0 * std::numbers::pi * 64.0;
  const auto [force, radial] = pressure_load(rho_in);
  const auto [force0, radial0] = pressure_load(1.0);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(force[a], 0.0, 1e-12);
  const double dp = (rho_in - 1.0) / 3.0;
  EXPECT_NEAR((radial - radial0) / (dp * area), 1.0, 0.02);
  EXPECT_EQ(radial0, 0.0);
  std::printf("membrane pressure: outward force / (Delta p x 4 pi R^2) = %.4f\n",
              radial / (dp * area));
}

TEST(ParticleBoundary, SpreadingToNodesKeepsTheTotalForce) {
  // Guards section 2.4's transfer: linear (barycentric) and Gaussian (2.15) weights are normalised
  // per link, so the nodal forces add up to the particle's force (round-off), and a Gaussian
  // narrower than the mesh puts each link's force on the triangle's nearest nodes.
  auto solver = FluidSolver::create(periodic_box(16, 0.9, {1e-5, 0, 0}), Precision::Double);
  PrescribedParticle sphere(icosphere(2, 4.5, {8, 8, 8}), {8, 8, 8}, {0, 0, 0}, {0, 0, 0});
  ParticleBoundary boundary(solver->params(), {ParticleSpec{ParticleKind::Solid}});
  const SurfaceState s = sphere.at(0.0);
  boundary.update(*solver, {s});
  solver->initialize([](int, int, int) { return NodeState{}; });
  solver->advance(50);
  const auto F = boundary.load(*solver, 0, {8, 8, 8}).force;
  for (Spreading how : {Spreading::Linear, Spreading::Gaussian}) {
    std::vector<double> f;
    boundary.nodal_forces(*solver, 0, s, how, 1.0, f);
    double sum[3] = {0, 0, 0};
    for (std::size_t j = 0; j < f.size() / 3; ++j)
      for (int a = 0; a < 3; ++a) sum[a] += f[3 * j + a];
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(sum[a], F[a], 1e-13 + 1e-12 * std::abs(F[0]));
  }
  EXPECT_GT(F[0], 0.0);  // the fluid drags the sphere along the body force
}

namespace {

/// Two solid spheres of radius 3 passing each other along x (centres `dy` apart in y) in a
/// periodic 24^3 box, 0.1 per update each. Returns the first NumericalInstability's text (empty
/// when they pass) and checks after every update that no node is claimed twice (the mask holds
/// exactly the nodes the two enclose).
std::string pass_two_spheres(double dy, int* updates) {
  auto solver = FluidSolver::create(periodic_box(24, 0.8), Precision::Double);
  ParticleBoundary boundary(solver->params(),
                            {ParticleSpec{ParticleKind::Solid}, ParticleSpec{ParticleKind::Solid}});
  solver->initialize([](int, int, int) { return NodeState{1.0, {0.0, 0.0, 0.0}}; });
  const double y0 = 12.0 - dy / 2, y1 = 12.0 + dy / 2;
  std::vector<double> v0, v1;
  for (*updates = 0; *updates < 80; ++*updates) {
    const double s = 0.1 * *updates;
    const TriangleMesh a = icosphere(3, 3.0, {8.0 + s, y0, 12.3}),
                       b = icosphere(3, 3.0, {16.0 - s, y1, 12.3});
    v0.assign(a.xyz.size(), 0.0);
    v1.assign(b.xyz.size(), 0.0);
    for (std::size_t i = 0; i < v0.size(); i += 3) v0[i] = 0.1, v1[i] = -0.1;
    try {
      boundary.update(*solver, {{a.xyz, v0, a.triangles}, {b.xyz, v1, b.triangles}});
    } catch (const lbfea::coupling::NumericalInstability& e) {
      return e.what();
    }
    std::size_t masked = 0;
    for (std::uint8_t m : boundary.solid_mask()) masked += m;
    EXPECT_EQ(masked, boundary.enclosed(0).size() + boundary.enclosed(1).size())
        << "update " << *updates;
    solver->advance(1);
  }
  return "";
}

}  // namespace

TEST(ParticleBoundary, TwoParticlesCloserThanALinkStopNamingBoth) {
  // Guards the defect: two particles could claim the same lattice link (both surfaces inside one
  // link length) and trade a node in one update, corrupting the solid mask. A (node, direction)
  // now belongs to at most one surface; spheres of radius 3 passing with centres 6.5 apart (a gap
  // of 0.5 spacing at closest) stop with a diagnosis naming both before any node is claimed twice;
  // at 9 apart (gap 3) they pass with the mask consistent at every update.
  int updates = 0;
  const std::string close = pass_two_spheres(6.5, &updates);
  EXPECT_NE(close.find("particles 0 and 1"), std::string::npos) << close;
  EXPECT_TRUE(close.find("particles too close") != std::string::npos ||
              close.find("particle overlap") != std::string::npos)
      << close;
  EXPECT_LT(updates, 80);
  EXPECT_EQ(pass_two_spheres(9.0, &updates), "");
  EXPECT_EQ(updates, 80);
}

TEST(ContactGuard, SurfaceWithinASpacingOfAWallStops) {
  // Guards the wall guard of the coupled fluid: a surface less than one spacing from a wall face
  // (its links would not end on fluid nodes) stops naming the particle and the face; at 1.5
  // spacings it runs. Walls on y (faces at 0 and 16), sphere of radius 4.
  FluidParams p = periodic_box(16, 0.8);
  p.faces.at(1, 0).kind = p.faces.at(1, 1).kind = FaceKind::Wall;
  const TriangleMesh near = icosphere(3, 4.0, {8.0, 4.5, 8.0}),
                     ok = icosphere(3, 4.0, {8.0, 5.5, 8.0});
  std::vector<double> v(near.xyz.size(), 0.0);
  EXPECT_NO_THROW(check_wall_clearance(whole_box(p), {{ok.xyz, v, ok.triangles}}, 7));
  try {
    check_wall_clearance(whole_box(p), {{ok.xyz, v, ok.triangles}, {near.xyz, v, near.triangles}},
                         7);
    FAIL() << "a surface 0.5 from the wall must stop the run";
  } catch (const lbfea::coupling::NumericalInstability& e) {
    EXPECT_EQ(e.check(), "wall contact");
    EXPECT_EQ(e.where(), "particle 1");
    EXPECT_NE(std::string(e.what()).find("y_low"), std::string::npos) << e.what();
  }
}

TEST(ContactGuard, SurfacesMayCrossALeesEdwardsFaceButNotSpanTheBox) {
  // Guards the Lees-Edwards faces' limits (paper 2.6): a surface may cross a face (its image is
  // seen from the other side), and the faces are not walls, with or without the near-contact
  // model (clearance 0); a surface wider than ny - 2 along y would meet its own image and stops
  // naming the particle.
  FluidParams p = periodic_box(16, 0.8);
  p.faces.at(1, 0).kind = p.faces.at(1, 1).kind = FaceKind::LeesEdwards;
  p.faces.lees_edwards_velocity = 0.01;
  EXPECT_FALSE(whole_box(p).touches_wall(1, 0));
  EXPECT_TRUE(whole_box(p).sheared[1]);
  const TriangleMesh across = icosphere(3, 4.0, {8.0, 15.5, 8.0}),
                     wide = icosphere(3, 7.2, {8.0, 8.0, 8.0});
  std::vector<double> v(wide.xyz.size(), 0.0);
  for (double clearance : {1.0, 0.0}) {
    EXPECT_NO_THROW(
        check_wall_clearance(whole_box(p), {{across.xyz, v, across.triangles}}, 7, clearance));
    try {
      check_wall_clearance(whole_box(p), {{wide.xyz, v, wide.triangles}}, 7, clearance);
      FAIL() << "a surface 14.4 across in a box 16 high must stop the run";
    } catch (const lbfea::coupling::NumericalInstability& e) {
      EXPECT_EQ(e.check(), "Lees-Edwards face");
      EXPECT_EQ(e.where(), "particle 0");
      EXPECT_NE(std::string(e.what()).find("its own image"), std::string::npos) << e.what();
    }
  }
}

TEST(ContactGuard, FluidFailureNamesTheNearestParticle) {
  // Guards the place a fluid check reports in a scene of particles: the node, then the particle
  // whose surface centroid is nearest (node (x,y,z) sits at x + 1/2 in the solver's frame).
  const TriangleMesh a = icosphere(2, 2.0, {4.5, 4.5, 4.5}),
                     b = icosphere(2, 2.0, {12.5, 12.5, 12.5});
  std::vector<double> v(a.xyz.size(), 0.0);
  using lbfea::coupling::protocol::Region;
  const Region walls = Region::whole({32, 32, 32}, {false, false, false}, {false, false, false});
  const std::string w = with_nearest_particle(
      "node (12,12,13)", {{a.xyz, v, a.triangles}, {b.xyz, v, b.triangles}}, walls);
  EXPECT_EQ(w.rfind("node (12,12,13), nearest particle 1 (centroid 1.0", 0), 0u) << w;
  EXPECT_EQ(with_nearest_particle("particle 0", {{a.xyz, v, a.triangles}}, walls), "particle 0");
  // Across a periodic face: node (30,4,4) is 6 from particle 0's centroid (4.5, 4.5, 4.5) through
  // the x face of a 32 box, 18 from particle 1's directly; a Lees-Edwards y face wraps too.
  const Region periodic = Region::whole({32, 32, 32}, {true, false, true}, {false, true, false});
  const std::string across = with_nearest_particle(
      "node (30,4,4)", {{a.xyz, v, a.triangles}, {b.xyz, v, b.triangles}}, periodic);
  EXPECT_EQ(across.rfind("node (30,4,4), nearest particle 0 (centroid 6.0", 0), 0u) << across;
  const std::string sheared = with_nearest_particle(
      "node (4,30,4)", {{a.xyz, v, a.triangles}, {b.xyz, v, b.triangles}}, periodic);
  EXPECT_EQ(sheared.rfind("node (4,30,4), nearest particle 0 (centroid 6.0", 0), 0u) << sheared;
}

// The geodesic sphere of frequency n (icosphere.hpp): 20 n^2 triangles, 10 n^2 + 2 nodes, every
// edge shared by exactly two triangles (closed), wound outward (positive volume), the same mesh as
// the icosphere at n = 2^level, and mean edge within 10 % of 1.1 R / n (the header's rule of
// thumb, from the icosahedron's edge 1.05 R shrinking as the faces are cut).
TEST(GeodesicSphere, ClosedOutwardAndCountedRight) {
  for (int n : {1, 3, 4, 5, 7}) {
    const TriangleMesh m = geodesic_sphere(n, 10.0, {1, 2, 3});
    EXPECT_EQ(m.triangles.size() / 3, std::size_t(20 * n * n)) << n;
    EXPECT_EQ(m.node_count(), std::size_t(10 * n * n + 2)) << n;
    std::map<std::pair<int, int>, int> edges;
    for (std::size_t t = 0; t < m.triangles.size(); t += 3)
      for (int k = 0; k < 3; ++k)
        ++edges[std::minmax(m.triangles[t + k], m.triangles[t + (k + 1) % 3])];
    for (const auto& [e, count] : edges) ASSERT_EQ(count, 2) << "n = " << n;
    EXPECT_GT(m.volume(), 0.0);
    EXPECT_NEAR(m.mean_edge_length() / (11.0 / n), 1.0, 0.1) << n;
  }
  EXPECT_EQ(geodesic_sphere(4, 5.0, {0, 0, 0}).node_count(),
            icosphere(2, 5.0, {0, 0, 0}).node_count());
  EXPECT_NEAR(geodesic_sphere(4, 5.0, {0, 0, 0}).volume(), icosphere(2, 5.0, {0, 0, 0}).volume(),
              1e-9);
}

namespace {

/// Eight membrane spheres on a 2 x 2 x 2 grid, neighbours' surfaces 0.35 apart (well inside a
/// link), wobbling so that links change between updates (at speeds that differ between the
/// spheres, so that their link lists are rebuilt at different updates), with the near-contact
/// model's rule on:
/// a link two surfaces cut goes to the nearer crossing.
struct CloseMembranes {
  std::vector<TriangleMesh> meshes;
  std::vector<std::vector<double>> vel;
  std::vector<std::vector<double>> at(int n) const {
    std::vector<std::vector<double>> x(meshes.size());
    for (std::size_t p = 0; p < meshes.size(); ++p) {
      x[p] = meshes[p].xyz;
      for (std::size_t k = 0; k < x[p].size(); ++k)
        x[p][k] += 0.03 * n * (0.5 + 0.15 * double(p)) * std::sin(double(7 * p + 3 * k) + 0.2 * n) *
                   (k % 3 == 1 ? 1.0 : 0.5);
    }
    return x;
  }
  CloseMembranes() {
    const double r = 3.8, pitch = 2 * r + 0.35;
    for (int k = 0; k < 8; ++k) {
      const std::array<double, 3> c{4.6 + pitch * (k & 1), 4.3 + pitch * ((k >> 1) & 1),
                                    4.45 + pitch * (k >> 2)};
      meshes.push_back(icosphere(3, r, c));
      vel.emplace_back(meshes.back().xyz.size(), 0.0);
      for (std::size_t j = 0; j < vel.back().size(); ++j) vel.back()[j] = 1e-3 * double(j % 5);
    }
  }
};

struct BoundaryRun {
  std::vector<std::vector<LinkCut>> cuts;                  ///< per particle, at the last update
  std::vector<std::vector<std::vector<LinkCut>>> history;  ///< per update, per particle
  std::vector<std::int64_t> searches;                      ///< per update: lists rebuilt
  std::vector<std::vector<double>> ub;
  std::int64_t shared = 0;
};

BoundaryRun run_close_membranes(int threads, int updates) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  const CloseMembranes scene;
  auto solver = FluidSolver::create(periodic_box(20, 0.8), Precision::Double);
  solver->initialize([](int, int, int) { return NodeState{}; });
  ParticleBoundary boundary(periodic_box(20, 0.8),
                            std::vector<ParticleSpec>(8, {ParticleKind::Membrane, 0.0}));
  boundary.allow_close_surfaces(true);
  BoundaryRun out;
  for (int n = 0; n < updates; ++n) {
    const auto x = scene.at(n);
    std::vector<SurfaceState> s;
    for (std::size_t p = 0; p < 8; ++p)
      s.push_back({x[p], scene.vel[p], scene.meshes[p].triangles});
    const BoundaryUpdate u = boundary.update(*solver, s);
    out.shared += u.shared;
    out.searches.push_back(u.searches);
    out.history.emplace_back();
    for (std::size_t p = 0; p < 8; ++p) {
      const auto c = boundary.cuts(p);
      out.history.back().emplace_back(c.begin(), c.end());
    }
    solver->advance(1);
  }
  for (std::size_t p = 0; p < 8; ++p) {
    const auto c = boundary.cuts(p);
    out.cuts.emplace_back(c.begin(), c.end());
  }
  omp_set_num_threads(saved);
  return out;
}

}  // namespace

TEST(ParticleBoundary, CloseMembranesGiveTheSameLinksOnOneAndTwoThreadsAndTheNearerCrossingWins) {
  // Particles are updated in parallel, each flagging the links another surface's list may hold
  // too, in an order that depends on the threads: the links must not. And the rule itself, against
  // an independent reference: every (node, direction) some surface cuts is kept by exactly one
  // surface, the one whose crossing is nearest the node (find_cut_links per surface, merged here).
  const BoundaryRun one = run_close_membranes(1, 12), two = run_close_membranes(2, 12);
  EXPECT_GT(one.shared, 0) << "the scene must have links two surfaces cut";
  EXPECT_EQ(one.shared, two.shared);
  for (std::size_t p = 0; p < 8; ++p) {
    ASSERT_EQ(one.cuts[p].size(), two.cuts[p].size()) << "particle " << p;
    for (std::size_t k = 0; k < one.cuts[p].size(); ++k) {
      EXPECT_EQ(one.cuts[p][k].node, two.cuts[p][k].node);
      EXPECT_EQ(one.cuts[p][k].dir, two.cuts[p][k].dir);
      EXPECT_EQ(one.cuts[p][k].q, two.cuts[p][k].q);
    }
  }
  // Reference at every update, in the link finder's frame (node i at i). The links two surfaces
  // may share are found through the surfaces' link lists (LinkTracker), which are rebuilt at
  // different updates for different surfaces: the rule must hold whichever were rebuilt.
  const CloseMembranes scene;
  const LatticeExtent L{20, 20, 20, {true, true, true}};
  bool staggered = false;
  for (std::size_t n = 1; n < one.searches.size(); ++n)
    staggered = staggered || (one.searches[n] > 0 && one.searches[n] < 8);
  EXPECT_TRUE(staggered) << "the scene must rebuild some lists but not all in one update";
  for (int n = 0; n < 12; ++n) {
    const auto x = scene.at(n);
    std::map<std::pair<std::int64_t, int>, std::pair<double, std::size_t>> nearest;
    for (std::size_t p = 0; p < 8; ++p) {
      std::vector<double> shifted = x[p];
      for (double& v : shifted) v -= 0.5;
      for (const LinkCut& c : find_cut_links(L, {shifted, scene.meshes[p].triangles})) {
        auto [it, fresh] = nearest.try_emplace({c.node, c.dir}, c.q, p);
        if (!fresh && c.q < it->second.first) it->second = {c.q, p};
      }
    }
    std::size_t kept = 0;
    for (std::size_t p = 0; p < 8; ++p)
      for (const LinkCut& c : one.history[std::size_t(n)][p]) {
        const auto it = nearest.find({c.node, c.dir});
        if (it == nearest.end()) continue;  // a reverse added for a membrane (q' = 1 - q)
        EXPECT_EQ(it->second.second, p) << "update " << n << " node " << c.node << " dir " << c.dir;
        ++kept;
      }
    EXPECT_EQ(kept, nearest.size())
        << "update " << n << ": every cut (node, direction) kept by one surface";
  }
}

TEST(ParticleBoundary, ALinkTwoSurfacesCutGoesToTheNearerCrossingWhenOnlyOneListWasRebuilt) {
  // Links two surfaces may share are found from the surfaces' link lists (LinkTracker), counted
  // when a list is rebuilt. Here one sphere stands still (its list is never rebuilt) while the
  // other jumps from 1.5 to 0.3 lattice units away in one update: its new list holds links its old
  // one did not, so the still sphere's links there were made before the new list was counted.
  // The nearer-crossing rule must hold all the same (each (node, direction) kept by one surface,
  // the nearer), as find_cut_links per surface says.
  const double r = 3.8;
  const std::array<double, 3> c0{6.3, 10.2, 10.35};
  const TriangleMesh still = icosphere(3, r, c0);
  const TriangleMesh moving0 = icosphere(3, r, {c0[0] + 2 * r + 1.5, c0[1] + 0.1, c0[2] - 0.2});
  const LatticeExtent L{20, 20, 20, {true, true, true}};
  auto solver = FluidSolver::create(periodic_box(20, 0.8), Precision::Double);
  solver->initialize([](int, int, int) { return NodeState{}; });
  ParticleBoundary boundary(periodic_box(20, 0.8),
                            std::vector<ParticleSpec>(2, {ParticleKind::Membrane, 0.0}));
  boundary.allow_close_surfaces(true);
  const std::vector<double> zero(still.xyz.size(), 0.0);
  std::int64_t shared = 0;
  for (int n = 0; n < 3; ++n) {
    std::vector<double> moved = moving0.xyz;
    const double jump = n == 0 ? 0.0 : 1.2 + 0.01 * (n - 1);
    for (std::size_t k = 0; k < moved.size(); k += 3) moved[k] -= jump;
    const BoundaryUpdate u = boundary.update(
        *solver, {{still.xyz, zero, still.triangles}, {moved, zero, moving0.triangles}});
    if (n == 1) {
      EXPECT_EQ(u.searches, 1) << "only the moving sphere's list is rebuilt";
    }
    shared += u.shared;
    std::map<std::pair<std::int64_t, int>, std::pair<double, std::size_t>> nearest;
    const std::vector<double>* xs[2] = {&still.xyz, &moved};
    for (std::size_t p = 0; p < 2; ++p) {
      std::vector<double> shifted = *xs[p];
      for (double& v : shifted) v -= 0.5;
      for (const LinkCut& cut : find_cut_links(L, {shifted, still.triangles})) {
        auto [it, fresh] = nearest.try_emplace({cut.node, cut.dir}, cut.q, p);
        if (!fresh && cut.q < it->second.first) it->second = {cut.q, p};
      }
    }
    std::size_t kept = 0;
    for (std::size_t p = 0; p < 2; ++p)
      for (const LinkCut& cut : boundary.cuts(p)) {
        const auto it = nearest.find({cut.node, cut.dir});
        if (it == nearest.end()) continue;  // a reverse added for a membrane (q' = 1 - q)
        EXPECT_EQ(it->second.second, p) << "update " << n << " node " << cut.node;
        ++kept;
      }
    EXPECT_EQ(kept, nearest.size()) << "update " << n << ": every (node, direction) kept once";
    solver->advance(1);
  }
  EXPECT_GT(shared, 0) << "the jump must bring the surfaces within a link";
}
