#include "fluid_lbm/setup/particle_case.hpp"

#include <cmath>

namespace lbfea::fluid {

namespace {

void check_membrane_pressure(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  if (f.string("analytic") != "membrane_pressure") return;
  const auto& parts = c.tables("fluid.particle");
  if (parts.size() != 1 || parts[0].string("kind") != "membrane" ||
      parts[0].string("motion") != "fixed")
    f.fail("analytic", "needs exactly one fixed [[fluid.particle]] of kind \"membrane\"");
  if (parts[0].real("interior_density") == 1.0)
    f.fail("analytic", "needs the membrane's interior_density != 1 (the pressure jump to measure)");
  if (f.string("initial") != "rest") f.fail("analytic", "needs initial = \"rest\"");
  const auto& g = f.reals("body_force");
  if (g[0] != 0.0 || g[1] != 0.0 || g[2] != 0.0)
    f.fail("body_force", "must be zero for membrane_pressure");
}

}  // namespace

void add_particle_schema(coupling::Schema& schema) {
  auto& p = schema.section("fluid.particle", "a particle with prescribed motion (lattice units)")
                .repeated();
  p.string("kind")
      .def("solid")
      .choices({"solid", "membrane"})
      .help("solid: enclosed nodes are not fluid; membrane: fluid on both sides");
  p.string("shape").def("sphere").choices({"sphere"}).help("surface generated here (an icosphere)");
  p.real("radius")
      .required()
      .greater_than(1.0, "the particle would not cut enough links")
      .dimension(coupling::units::dim::Length)
      .help("sphere radius (mesh vertices lie on it)");
  p.integer("mesh_level")
      .def(3)
      .at_least(0)
      .at_most(6, "the mesh would be far finer than the lattice")
      .help("icosphere subdivisions: 20 * 4^level triangles, edge ~ 1.1 R / 2^level");
  p.integer("mesh_frequency")
      .def(0)
      .at_least(0)
      .at_most(64, "the mesh would be far finer than the lattice")
      .help(
          "instead of mesh_level: a geodesic sphere of frequency n, 20 n^2 triangles, edge ~ 1.1 R "
          "/ n (any l_FEA; 0 = use mesh_level)");
  p.boolean("fit_volume")
      .def(false)
      .help(
          "scale the mesh about its centre so that it encloses 4/3 pi R^3 (its nodes then lie "
          "just outside the sphere, its facets straddle it; the solid's meshes are fitted so)");
  p.reals("centre")
      .required()
      .length(3)
      .dimension(coupling::units::dim::Length)
      .help("centre at t = 0 (node i sits at i + 1/2)");
  p.string("motion")
      .def("fixed")
      .choices({"fixed", "prescribed"})
      .help("fixed, or moved rigidly at velocity / angular_velocity");
  p.reals("velocity")
      .def(std::vector<double>{0.0, 0.0, 0.0})
      .length(3)
      .dimension(coupling::units::dim::Velocity)
      .help("prescribed translation");
  p.reals("angular_velocity")
      .def(std::vector<double>{0.0, 0.0, 0.0})
      .length(3)
      .dimension(coupling::units::dim::Rate)
      .help("prescribed rotation about the centre");
  p.real("interior_tau")
      .def(0.0)
      .at_least(0.0)
      .help("membranes: relaxation time inside; 0 = fluid.tau");
  p.real("interior_density").def(1.0).greater_than(0.0).help("membranes: initial density inside");
}

/// analytic = "approaching_spheres": two solid spheres of one radius closing along their line of
/// centres at equal and opposite velocity; "sphere_wall_approach": one solid sphere moving along y
/// towards a wall; both with [contact] enabled (the gaps go below a link).
void check_approach(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  const std::string an = f.string("analytic");
  if (an != "approaching_spheres" && an != "sphere_wall_approach") return;
  const auto& parts = c.tables("fluid.particle");
  const bool pair = an == "approaching_spheres";
  if (parts.size() != (pair ? 2u : 1u))
    f.fail("analytic", pair ? "needs exactly two [[fluid.particle]] spheres"
                            : "needs exactly one [[fluid.particle]] sphere");
  for (const auto& p : parts)
    if (p.string("kind") != "solid" || p.string("motion") != "prescribed")
      p.fail("motion", "must be \"prescribed\" on a \"solid\" sphere for " + an);
  const auto& u = parts[0].reals("velocity");
  if (u[0] == 0.0 && u[1] == 0.0 && u[2] == 0.0)
    parts[0].fail("velocity", "must be nonzero: the sphere closes the gap for " + an);
  if (!c.has("contact") || !c.table("contact").boolean("enabled"))
    f.fail("analytic", an + " needs [contact] enabled = true (the gap closes below a link)");
  if (pair) {
    const auto& v = parts[1].reals("velocity");
    const auto& x0 = parts[0].reals("centre");
    const auto& x1 = parts[1].reals("centre");
    double d[3], dn = 0, un = 0, cross = 0;
    for (int a = 0; a < 3; ++a) {
      d[a] = x1[a] - x0[a];
      dn += d[a] * d[a];
      un += u[a] * u[a];
      if (v[a] != -u[a]) parts[1].fail("velocity", "must be minus particle 0's velocity");
    }
    for (int a = 0; a < 3; ++a) {
      const double w = d[(a + 1) % 3] * u[(a + 2) % 3] - d[(a + 2) % 3] * u[(a + 1) % 3];
      cross += w * w;
    }
    if (cross > 1e-12 * dn * un || d[0] * u[0] + d[1] * u[1] + d[2] * u[2] <= 0.0)
      parts[0].fail("velocity", "must point along the line of centres, towards particle 1");
    if (parts[0].real("radius") != parts[1].real("radius"))
      parts[1].fail("radius", "must equal particle 0's (the reference is for equal spheres)");
  } else {
    if (u[0] != 0.0 || u[2] != 0.0)
      parts[0].fail("velocity", "must be along y, towards the y_low or y_high wall");
    if (f.string("y_low") == "periodic") f.fail("y_low", "must be a wall for " + an);
  }
}

void check_particle_case(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  const auto& parts = c.tables("fluid.particle");
  const int n[3] = {int(f.integer("nx")), int(f.integer("ny")), int(f.integer("nz"))};
  const char* lo[3] = {"x_low", "y_low", "z_low"};
  for (const auto& p : parts) {
    const bool membrane = p.string("kind") == "membrane";
    if (!membrane && p.given("interior_tau"))
      p.fail("interior_tau", "is for membranes only (kind = \"membrane\")");
    if (!membrane && p.given("interior_density"))
      p.fail("interior_density", "is for membranes only (kind = \"membrane\")");
    if (p.real("interior_tau") != 0.0 && !(p.real("interior_tau") > 0.5))
      p.fail("interior_tau", "must be > 0.5 (the interior viscosity would not be positive), or 0");
    const bool prescribed = p.string("motion") == "prescribed";
    for (const char* k : {"velocity", "angular_velocity"}) {
      const auto& v = p.reals(k);
      if (!prescribed && (v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0))
        p.fail(k, "is only used with motion = \"prescribed\"; set it or remove the key");
    }
    const auto& u = p.reals("velocity");
    if (std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * std::sqrt(3.0) >= f.real("mach_limit"))
      p.fail("velocity", "exceeds fluid.mach_limit; lower the particle speed");
    const double r = p.real("radius");
    const auto& x = p.reals("centre");
    for (int a = 0; a < 3; ++a) {
      if (f.string(lo[a]) == "periodic") {
        if (2.0 * r + 2.0 > n[a])
          p.fail("radius", "leaves no fluid across the periodic box; enlarge the box");
        continue;
      }
      // Near a wall a link of the particle would leave the lattice; keep 1.5 spacings clear.
      if (prescribed && u[a] != 0.0 && f.string("analytic") != "sphere_wall_approach")
        p.fail("velocity", "moves towards a wall face; only periodic axes may carry a translation");
      if (x[a] - r < 1.5 || x[a] + r > n[a] - 1.5)
        p.fail("centre",
               "puts the sphere within 1.5 spacings of a wall face; move it or shrink it");
    }
  }
  check_membrane_pressure(c);
  check_approach(c);
  if (f.string("analytic") == "periodic_sphere_drag") {
    if (parts.size() != 1 || parts[0].string("kind") != "solid")
      f.fail("analytic", "needs exactly one [[fluid.particle]] of kind \"solid\"");
    for (const char* k : lo)
      if (f.string(k) != "periodic")
        f.fail("analytic", "needs a periodic box (every face periodic)");
    const auto& g = f.reals("body_force");
    if (g[0] == 0.0 && g[1] == 0.0 && g[2] == 0.0)
      f.fail("analytic",
             "needs a body_force to drive the flow through the array, e.g. [1e-6, 0, 0]");
  }
}

std::vector<ParticleSetup> read_particles(const coupling::Case& c) {
  std::vector<ParticleSetup> out;
  for (const auto& p : c.tables("fluid.particle")) {
    ParticleSetup s;
    s.spec.kind = p.string("kind") == "membrane" ? ParticleKind::Membrane : ParticleKind::Solid;
    s.spec.interior_tau = p.real("interior_tau");
    s.radius = p.real("radius");
    s.mesh_level = int(p.integer("mesh_level"));
    s.mesh_frequency = int(p.integer("mesh_frequency"));
    s.fit_volume = p.boolean("fit_volume");
    const auto& x = p.reals("centre");
    s.centre = {x[0], x[1], x[2]};
    s.prescribed = p.string("motion") == "prescribed";
    const auto& u = p.reals("velocity");
    const auto& w = p.reals("angular_velocity");
    s.velocity = {u[0], u[1], u[2]};
    s.angular_velocity = {w[0], w[1], w[2]};
    s.interior_density = p.real("interior_density");
    out.push_back(s);
  }
  return out;
}

}  // namespace lbfea::fluid
