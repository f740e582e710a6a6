#include "solid_fea/app/solid_case.hpp"
#include "coupling_protocol/contact/near_contact.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "coupling_protocol/endpoint/participant.hpp"
#include "solid_fea/app/group_conditions.hpp"
#include "solid_fea/app/studies.hpp"
#include "solid_fea/assembly/static_solve.hpp"
#include "solid_fea/coupled/coupled_case.hpp"
#include "solid_fea/coupled/participant.hpp"
#include "solid_fea/coupled/placement.hpp"
#include "solid_fea/integrate/constrained_newmark.hpp"
#include "solid_fea/io/surface_writer.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/mesh/gmsh.hpp"
#include "solid_fea/modal/modal.hpp"

namespace lbfea::solid {

using coupling::Case;
using coupling::CaseTable;
using coupling::InputError;
using nlohmann::json;

namespace {

/// [solid]: the analysis, the time integration and the solver.
void add_solver_keys(coupling::Schema& schema) {
  auto& s = schema.section("solid", "the finite-element particle solver (lbfea-solid)");
  s.string("analysis")
      .def(to_string(Analysis::Transient))
      .choices(words<Analysis>())
      .help(
          "transient: Newmark in time; static: K x = F with supports; modal: frequencies per type");
  s.real("dt")
      .def(1.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Time)
      .help(
          "solid time step (lattice units); standalone runs only: a coupled case steps the solid "
          "every "
          "coupling.solid_substeps lattice steps");
  s.real("newmark_beta")
      .def(0.25)
      .greater_than(0)
      .at_most(0.5)
      .help("Newmark beta: 1/4 unconditionally stable; 1/6 (paper) needs dt/T_min <= 0.551");
  s.real("newmark_gamma").def(0.5).at_least(0.5).help("Newmark gamma (1/2: no numerical damping)");
  s.string("mass").def("lumped").choices({"lumped", "consistent"}).help("mass matrix");
  s.string("solver")
      .def("sparse")
      .choices({"sparse", "dense"})
      .help("sparse: CHOLMOD factor of K'; dense: precomputed inverse (the paper's O(n^2))");
  s.integer("threads").def(0).at_least(0).help(
      "threads for the particle solves (0: OMP_NUM_THREADS / all cores)");
  s.string("supports")
      .def("minimal")
      .choices({"minimal", "simply_supported_edges", "none"})
      .help(
          "static analysis: minimal = 3-2-1 supports removing rigid motion only; "
          "simply_supported_edges = plate edges w = 0 (in-plane and drilling DOFs held); "
          "[[solid.support]] sections replace the default (any other value with them is an error)");
  s.string("verify")
      .def("none")
      .choices(words<Study>())
      .help(
          "verification study against an analytic reference (uses the first type and "
          "[solid.load]); capsule_shear, inflated_sphere, settling_sphere, sphere_stresslet, "
          "pair_passing, cubic_array and rbc_deformation are the paper's coupled checks (3.1-3.6, "
          "Figs. 11 and 12)");
  s.reals("refine_l_fea")
      .def(std::vector<double>{})
      .help(
          "extra mesh sizes for the verification study; with them summary.json reports "
          "observed_order");
  s.real("max_deformation")
      .def(0.5)
      .greater_than(0)
      .help(
          "largest body-frame displacement, as a fraction of the particle's rms radius, before the "
          "run stops: beyond it the small-deformation model of section 2.2 does not hold "
          "(corotational types: max_strain instead)");
  s.real("max_strain")
      .def(0.5)
      .greater_than(0)
      .help(
          "corotational types: the largest element strain (the rms distance of a triangle's nodes "
          "from its turned reference shape over the triangle's size) before the run stops");
  s.real("breathing_steps_per_period")
      .def(200.0)
      .at_least(20)
      .help("shell_breathing: transient steps per period");
  s.real("breathing_periods").def(6.0).at_least(2).help("shell_breathing: periods to run");
}

/// [[solid.type]]: a particle type's mesh and material.
void add_type_section(coupling::Schema& schema) {
  auto& t = schema.section("solid.type", "a particle type (mesh, material); repeat for several")
                .repeated();
  t.string("name").required().help("name the particles refer to");
  t.string("kind")
      .def(to_string(TypeKind::Shell))
      .choices(words<TypeKind>())
      .help(
          "shell: 3-node shells (membranes, capsules, RBCs); solid: tetrahedra; rigid: 6 DOF body; "
          "oscillator: a plate on a spring and damper along its normal (coupling-stability "
          "experiments)");
  t.string("shape")
      .def(to_string(Shape::Sphere))
      .choices(words<Shape>())
      .help("built-in shape or Gmsh file");
  t.real("radius")
      .def(10.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Length)
      .help("sphere radius");
  t.reals("semi_axes")
      .def(std::vector<double>{4.0, 4.0, 1.1})
      .length(3)
      .dimension(coupling::units::dim::Length)
      .help("ellipsoid semi-axes a, b, c");
  t.real("diameter")
      .def(24.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Length)
      .help("rbc: major diameter (the paper: 24 lattice units)");
  t.real("side")
      .def(20.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Length)
      .help("plate: side of the square");
  t.real("l_fea")
      .def(2.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Length)
      .help("target mean element edge length");
  t.string("fit")
      .def("volume")
      .choices({"nodes", "volume"})
      .help(
          "sphere, ellipsoid, rbc: nodes = polyhedron inscribed (nodes on the surface, volume "
          "O(l_fea^2) short: 1.5 % at R = 10, l_fea = 2); volume = then scaled about its centre to "
          "enclose the analytic volume (what the fluid sees: buoyancy, drag, a capsule's volume)");
  t.string("gmsh_file").def("").help("shape gmsh: MSH 4.1 ASCII file, relative to the case file");
  t.real("E")
      .def(1.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Stress)
      .help("Young's modulus");
  t.real("nu")
      .def(0.3)
      .greater_than(-1)
      .less_than(0.5, "the material would not be elastic")
      .help("Poisson ratio");
  t.real("rho")
      .def(1.0)
      .greater_than(0)
      .dimension(coupling::units::dim::Density)
      .help("density (mass per volume)");
  t.boolean("held_in_place")
      .def(false)
      .help(
          "rigid: the body's velocity and spin follow the loads but its position and orientation "
          "stay: the instantaneous flow of a configuration that is not advected (Fig. 11's cubic "
          "array; with fluid.lees_edwards_offset = \"held\" between Lees-Edwards faces)");
  t.real("thickness")
      .def(0.1)
      .greater_than(0)
      .dimension(coupling::units::dim::Length)
      .help("shell thickness");
  t.real("membrane_shear_modulus")
      .def(0.0)
      .at_least(0)
      .dimension(coupling::units::dim::Tension)
      .help("G_M (2D); with bending_stiffness replaces E and thickness (formulas.md)");
  t.real("bending_stiffness")
      .def(0.0)
      .at_least(0)
      .dimension(coupling::units::dim::Energy)
      .help("k_b; used with membrane_shear_modulus");
  t.real("areal_mass").def(1.0).greater_than(0).help("oscillator: mass per unit plate area");
  t.real("areal_stiffness")
      .def(0.0)
      .at_least(0)
      .help("oscillator: spring stiffness per unit plate area");
  t.real("areal_damping").def(0.0).at_least(0).help("oscillator: damping per unit plate area");
  t.real("drilling").def(1e-3).greater_than(0).help("drilling stiffness factor (small)");
  t.boolean("corotational")
      .def(false)
      .help(
          "shells: take each triangle's own rotation out before its linear stiffness acts "
          "(assembly/corotation.hpp), for membranes whose triangles turn far against the "
          "particle's frame (dense suspensions); false: the paper's linear shell");
  t.integer("corotation_passes")
      .def(0)
      .at_least(0)
      .help(
          "corotational: re-solves per step that evaluate the corotated force at the last "
          "solve's end (0: once, at the Newmark predictor); more only for stiff shells, see "
          "docs/validation/suspension_small.md");
  t.reals("damping_ratios")
      .def(std::vector<double>{0.0, 0.0})
      .length(2)
      .help("Rayleigh damping ratios zeta1, zeta2");
  t.reals("damping_frequencies")
      .def(std::vector<double>{0.1, 1.0})
      .length(2)
      .dimension(coupling::units::dim::Rate)
      .help("circular frequencies omega1, omega2 where the ratios apply");
}

/// [[solid.particle]] (and the placement sections), [solid.load].
void add_particle_and_load_sections(coupling::Schema& schema) {
  auto& p = schema.section("solid.particle", "one particle; repeat for several").repeated();
  p.string("type").required().help("name of a [[solid.type]]");
  p.reals("position")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Length)
      .help("centre of mass");
  p.reals("rotation")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .help("rotation vector of the body axes (rad)");
  p.reals("velocity")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Velocity)
      .help("initial velocity");
  p.reals("angular_velocity")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Rate)
      .help("initial angular velocity");

  add_placement_sections(schema);

  auto& l = schema.section("solid.load", "prescribed loads of a standalone run").optional();
  l.real("pressure")
      .def(0.0)
      .dimension(coupling::units::dim::Stress)
      .help("uniform internal pressure on every surface (> 0 inflates)");
  l.reals("history_times")
      .def(std::vector<double>{})
      .dimension(coupling::units::dim::Time)
      .help("load factor history: times (increasing)");
  l.reals("history_values")
      .def(std::vector<double>{})
      .help("load factor history: values (held after the last)");
  l.integers("nodal_force_nodes")
      .def(std::vector<std::int64_t>{})
      .help("nodes (0-based) that carry nodal_force");
  l.reals("nodal_force")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Force)
      .help("force on each listed node (lab frame)");
  add_group_sections(schema);
}

}  // namespace

void add_solid_sections(coupling::Schema& schema) {
  add_solver_keys(schema);
  add_type_section(schema);
  add_particle_and_load_sections(schema);
}

coupling::Schema solid_schema() {
  coupling::Schema s = coupling::Schema::with_common_sections();
  add_solid_sections(s);
  add_coupled_keys(s);
  coupling::contact::add_contact_section(s);
  s.foreign("fluid");
  s.foreign("coupling");
  return s;
}

namespace {

const CaseTable* load_table(const Case& c) {
  return c.has("solid.load") ? &c.table("solid.load") : nullptr;
}

double history_factor(const CaseTable* load, double t) {
  if (!load) return 1.0;
  const auto& ts = load->reals("history_times");
  const auto& vs = load->reals("history_values");
  if (ts.empty()) return 1.0;
  if (t <= ts.front()) return vs.front();
  for (std::size_t i = 1; i < ts.size(); ++i)
    if (t <= ts[i]) return vs[i - 1] + (vs[i] - vs[i - 1]) * (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
  return vs.back();
}

}  // namespace

void check_solid_case(const Case& c) {
  const CaseTable& s = c.table("solid");
  const auto& types = c.tables("solid.type");
  if (types.empty())
    s.fail("analysis",
           "needs at least one [[solid.type]]; add one (see cases/shell_breathing.toml)");
  std::map<std::string, const CaseTable*> names;
  for (const auto& t : types) {
    if (!names.emplace(t.string("name"), &t).second)
      t.fail("name", "is used by two types; give each type its own name");
    const TypeKind kind = kind_of(t);
    const Shape shape = shape_of(t);
    if (shape == Shape::Gmsh && t.string("gmsh_file").empty())
      t.fail("shape", "needs solid.type.gmsh_file");
    if ((shape == Shape::Gmsh || shape == Shape::Plate) && t.given("fit"))
      t.fail("fit", "applies to the built-in closed shapes (sphere, ellipsoid, rbc); a " +
                        std::string(to_string(shape)) +
                        " mesh is used as given: remove solid.type.fit");
    if (kind == TypeKind::Solid && (shape == Shape::Rbc || shape == Shape::Plate))
      t.fail("shape", "has no tetrahedral mesh; solid types are sphere, ellipsoid or gmsh");
    if (kind == TypeKind::Oscillator && shape != Shape::Plate)
      t.fail("shape", "must be \"plate\" for an oscillator (a flat plate on a spring)");
    if (kind == TypeKind::Rigid && shape == Shape::Plate)
      t.fail("shape", "is not a closed surface; a rigid type needs one");
    if (kind != TypeKind::Rigid && t.boolean("held_in_place"))
      t.fail("held_in_place",
             "applies to rigid types only (a deformable body held in place would still deform "
             "with the flow); set kind = \"rigid\" or remove the key");
    if ((t.real("membrane_shear_modulus") > 0) != (t.real("bending_stiffness") > 0))
      t.fail("membrane_shear_modulus", "and bending_stiffness must be given together (or neither)");
    if (kind != TypeKind::Shell && t.boolean("corotational"))
      t.fail("corotational", "applies to shell types only; remove the key or set it false");
    if (!t.boolean("corotational") && t.integer("corotation_passes") > 0)
      t.fail("corotation_passes", "applies with corotational = true only");
    const auto& w = t.reals("damping_frequencies");
    if (w[0] <= 0 || w[1] <= 0 || w[0] == w[1])
      t.fail("damping_frequencies", "must be two different positive circular frequencies");
  }
  if (has_group_conditions(c)) {
    const CaseTable& first = types.front();
    const TypeKind kind = kind_of(first);
    const auto& key = c.tables("solid.support").empty() ? c.tables("solid.load.group").front()
                                                        : c.tables("solid.support").front();
    if (shape_of(first) != Shape::Gmsh || (kind != TypeKind::Shell && kind != TypeKind::Solid))
      key.fail("group",
               "refers to a Gmsh physical group of the first [[solid.type]] (" +
                   first.string("name") +
                   "), which must be a shell or solid type with shape = \"gmsh\" and a gmsh_file");
    if (coupling::protocol::is_coupled_case(c))
      key.fail("group",
               "applies to standalone solid runs; a coupled case's loads come from the "
               "fluid (remove [[solid.support]] and [[solid.load.group]])");
    if (analysis_of(s) == Analysis::Modal)
      key.fail("group",
               "applies to static and transient runs; solid.analysis = \"modal\" takes "
               "no supports or loads");
    if (!c.tables("solid.support").empty() && analysis_of(s) == Analysis::Transient) {
      if (types.size() != 1)
        key.fail("group",
                 "supports the first type's mesh as one structure; a supported transient "
                 "run has exactly one [[solid.type]] (remove the others)");
      if (!c.tables("solid.particle").empty())
        c.tables("solid.particle")
            .front()
            .fail("type",
                  "is not used: a supported structure ([[solid.support]]) is the first type's mesh "
                  "as "
                  "placed in its gmsh_file; remove the [[solid.particle]] sections");
    }
  }
  for (const auto& p : c.tables("solid.particle"))
    if (!names.count(p.string("type")))
      p.fail(
          "type", "names no [[solid.type]]; known: " + [&] {
            std::string k;
            for (const auto& [n, t] : names) k += (k.empty() ? "" : ", ") + n;
            return k;
          }());
  for (const auto& p : c.tables("solid.population")) {
    const auto t = names.find(p.string("type"));
    if (t == names.end()) p.fail("type", "names no [[solid.type]]");
    if (kind_of(*t->second) == TypeKind::Oscillator || shape_of(*t->second) == Shape::Plate)
      p.fail("type", "is an open plate; a population needs a closed particle type");
    if ((p.integer("count") > 0) == (p.real("volume_fraction") > 0.0))
      p.fail("count", "and solid.population.volume_fraction: give exactly one of them, > 0");
    if (!coupling::protocol::is_coupled_case(c))
      p.fail("type",
             "is packed into the fluid's box: a population needs a coupled case (with "
             "[fluid])");
  }
  for (const auto& t : types)
    if (kind_of(t) == TypeKind::Oscillator && has_populations(c))
      t.fail("kind",
             "is an oscillator, whose plate spans the box: it cannot share a case with a "
             "[[solid.population]]");
  const std::size_t n_explicit = explicit_particles(c).size();  // reads and checks the CSV
  const Analysis analysis = analysis_of(s);
  const Study verify = study_of(s);
  if (analysis == Analysis::Transient && n_explicit == 0 && !has_populations(c) &&
      c.tables("solid.support").empty())
    s.fail("analysis",
           "is transient but the case has no particle; add a [[solid.particle]], "
           "solid.particles_csv or a [[solid.population]]");
  if (const CaseTable* l = load_table(c)) {
    const auto &ts = l->reals("history_times"), &vs = l->reals("history_values");
    if (ts.size() != vs.size())
      l->fail("history_values", "must have as many entries as history_times");
    for (std::size_t i = 1; i < ts.size(); ++i)
      if (!(ts[i] > ts[i - 1])) l->fail("history_times", "must be strictly increasing");
  }
  const CaseTable& first = types.front();
  auto need = [&](TypeKind kind, Shape shape, Analysis an) {
    if (kind_of(first) != kind || shape_of(first) != shape)
      s.fail("verify", "needs the first [[solid.type]] to be kind = \"" +
                           std::string(to_string(kind)) + "\", shape = \"" + to_string(shape) +
                           "\"");
    if (analysis != an)
      s.fail("verify", "runs with solid.analysis = \"" + std::string(to_string(an)) + "\"");
  };
  if (verify == Study::ShellInflation) need(TypeKind::Shell, Shape::Sphere, Analysis::Static);
  if (verify == Study::PlateBending) need(TypeKind::Shell, Shape::Plate, Analysis::Static);
  if (verify == Study::ShellBreathing) need(TypeKind::Shell, Shape::Sphere, Analysis::Modal);
  if ((verify == Study::ShellInflation || verify == Study::PlateBending) &&
      (!load_table(c) || load_table(c)->real("pressure") == 0))
    s.fail("verify", "needs a load: set solid.load.pressure");
  if (analysis == Analysis::Static && kind_of(first) == TypeKind::Rigid)
    s.fail("analysis", "static needs an elastic type");
  // Last: the placement check packs the populations, which needs valid types.
  if (coupling::protocol::is_coupled_case(c)) check_coupled_case(c);
}

namespace {

MeshFit mesh_fit(const CaseTable& type) {
  return type.string("fit") == "nodes" ? MeshFit::Nodes : MeshFit::Volume;
}

}  // namespace

TypeDescription build_type(const CaseTable& t, const CaseTable& solid,
                           const std::filesystem::path& case_dir, double shell_E, double dt) {
  TypeDescription d;
  d.name = t.string("name");
  d.kind = kind_of(t);
  d.shape = shape_of(t);
  d.shell.material = {t.real("E"), t.real("nu"), t.real("rho")};
  d.shell.thickness = t.real("thickness");
  d.shell.drilling = t.real("drilling");
  if (t.real("membrane_shear_modulus") > 0) {
    d.shell = from_membrane(t.real("membrane_shear_modulus"), t.real("bending_stiffness"),
                            t.real("nu"), t.real("rho"));
    d.shell.drilling = t.real("drilling");
  }
  if (shell_E > 0) d.shell.material.E = shell_E;
  d.solid = {t.real("E"), t.real("nu"), t.real("rho")};
  const double l = t.real("l_fea");
  const auto& ax = t.reals("semi_axes");
  const Vec3 axes(ax[0], ax[1], ax[2]);
  GmshMesh gm;
  if (d.shape == Shape::Gmsh) {
    std::filesystem::path f = t.string("gmsh_file");
    if (f.is_relative()) f = case_dir / f;
    gm = read_gmsh(f);
    d.gmsh = std::make_shared<const GmshMesh>(gm);
    if (d.kind == TypeKind::Solid && gm.tets.empty())
      t.fail("gmsh_file", "has no tetrahedra for a solid type");
    if (d.kind != TypeKind::Solid && gm.triangles.empty())
      t.fail("gmsh_file", "has no triangles for a " + std::string(to_string(d.kind)) + " type");
  }
  // The analytic volume a built-in closed shape's mesh is fitted to (0: used as generated).
  const double fit_to = mesh_fit(t) != MeshFit::Volume ? 0.0
                        : d.shape == Shape::Sphere     ? sphere_enclosed_volume(t.real("radius"))
                        : d.shape == Shape::Ellipsoid  ? ellipsoid_enclosed_volume(axes)
                        : d.shape == Shape::Rbc        ? rbc_enclosed_volume(t.real("diameter"))
                                                       : 0.0;
  auto surface_mesh = [&]() -> SurfaceMesh {
    SurfaceMesh m;
    if (d.shape == Shape::Sphere)
      m = sphere_surface(t.real("radius"), l);
    else if (d.shape == Shape::Ellipsoid)
      m = ellipsoid_surface(axes, l);
    else if (d.shape == Shape::Rbc)
      m = rbc_surface(t.real("diameter"), l);
    else if (d.shape == Shape::Plate)
      return square_plate(t.real("side"),
                          std::max(1, static_cast<int>(std::lround(t.real("side") / l))));
    else
      return gm.surface();
    if (fit_to > 0) fit_volume(m, fit_to);
    return m;
  };
  FeTypeOptions opt;
  opt.mass = solid.string("mass") == "consistent" ? MassKind::Consistent : MassKind::Lumped;
  opt.newmark = {dt > 0 ? dt : solid.real("dt"), solid.real("newmark_beta"),
                 solid.real("newmark_gamma")};
  opt.solver = solid.string("solver") == "dense" ? SolverKind::Dense : SolverKind::Sparse;
  opt.corotational = t.boolean("corotational");
  opt.corotation_passes = static_cast<int>(t.integer("corotation_passes"));
  const auto &z = t.reals("damping_ratios"), &w = t.reals("damping_frequencies");
  opt.damping = Rayleigh::from_ratios(z[0], w[0], z[1], w[1]);
  try {
    if (d.kind == TypeKind::Shell) {
      SurfaceMesh m = surface_mesh();
      d.quality = quality(m);
      d.fe = std::make_shared<FeParticleType>(d.name, FeModel::shell_model(m, d.shell), m.triangles,
                                              opt);
    } else if (d.kind == TypeKind::Solid) {
      VolumeMesh v = d.shape == Shape::Sphere      ? sphere_volume(t.real("radius"), l)
                     : d.shape == Shape::Ellipsoid ? ellipsoid_volume(axes, l)
                                                   : gm.volume();
      if (fit_to > 0) fit_volume(v, fit_to);
      d.quality = quality(v);
      d.fe = std::make_shared<FeParticleType>(d.name, FeModel::solid_model(v, d.solid),
                                              boundary_surface(v).triangles, opt);
    } else if (d.kind == TypeKind::Oscillator) {
      // A flat plate on a spring and damper along its normal, body x (the cyclic permutation
      // (x, y, z) -> (z, x, y) turns the generated plate's normal z into x: the fluid's inside test
      // casts its rays along x, so the plate must face x); per-area data times the plate area.
      SurfaceMesh m = surface_mesh();
      for (auto& x : m.nodes) x = Vec3(x.z(), x.x(), x.y());
      d.quality = quality(m);
      const double area = t.real("side") * t.real("side");
      auto r = std::make_shared<RigidParticleType>();
      r->name = d.name;
      r->surface = m;
      r->mass = t.real("areal_mass") * area;
      r->inertia = r->mass * Eigen::Matrix3d::Identity();  // unused: a tethered body does not turn
      r->tether =
          Tether{Vec3::UnitX(), t.real("areal_stiffness") * area, t.real("areal_damping") * area,
                 solid.real("newmark_beta"), solid.real("newmark_gamma")};
      d.rigid = r;
    } else {
      SurfaceMesh m = surface_mesh();
      d.quality = quality(m);
      d.rigid = std::make_shared<RigidParticleType>(
          RigidParticleType::solid_of(d.name, m, t.real("rho")));
      d.rigid->held = t.boolean("held_in_place");
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    t.fail("name", std::string("cannot be built: ") + e.what());
  }
  return d;
}

namespace {

json quality_json(const MeshQuality& q) {
  return {{"nodes", q.nodes},
          {"elements", q.elements},
          {"mean_edge", q.mean_edge},
          {"edge_spread", q.edge_spread},
          {"min_angle_deg", q.min_angle_deg},
          {"area", q.area},
          {"volume", q.volume}};
}

}  // namespace

// Modal summary of an FE type; dense below 4000 DOF, else power iteration for omega_max only.
json modal_json(const FeParticleType& T, const NewmarkParams& p, coupling::Log& log,
                double* omega_max_out) {
  json j;
  double omega_max;
  if (T.model().dofs() <= 4000) {
    ModalResult r = modal_analysis(T.K(), T.M(), false);
    omega_max = r.omega_max;
    j = {{"rigid_modes", r.rigid_modes},
         {"omega_min_elastic", r.omega_min_nonzero},
         {"omega_max", r.omega_max}};
  } else {
    omega_max = estimate_omega_max(T.K(), T.M());
    j = {{"omega_max_estimate", omega_max}};
  }
  const double t_min = 2 * M_PI / omega_max;
  j["t_min"] = t_min;
  j["recommended_dt"] = 0.1 * t_min;
  j["dt_over_t_min"] = p.dt / t_min;
  const double limit = newmark_stability_limit(p.beta, p.gamma, omega_max);
  if (std::isfinite(limit)) j["dt_stability_limit"] = limit;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "type %s: omega_max %.5g, T_min %.5g, dt/T_min %.4g (paper's rule: < 0.1)",
                T.name().c_str(), omega_max, t_min, p.dt / t_min);
  log.info(buf);
  if (p.dt > limit) {
    std::snprintf(
        buf, sizeof buf,
        "type %s: dt = %.5g exceeds the Newmark stability limit %.5g for beta = %.4g, gamma = %.4g "
        "(dt/T_min must be <= %.4g); the run will grow without bound: lower solid.dt or use beta = "
        "0.25",
        T.name().c_str(), p.dt, limit, p.beta, p.gamma, limit / t_min);
    log.warn(buf);
  } else if (p.dt > 0.1 * t_min) {
    std::snprintf(buf, sizeof buf,
                  "type %s: dt/T_min = %.3g is above the paper's 0.1 (stable, but the highest "
                  "modes are not resolved)",
                  T.name().c_str(), p.dt / t_min);
    log.info(buf);
  }
  if (omega_max_out) *omega_max_out = omega_max;
  return j;
}

namespace {

// A study point's figures; errors as magnitudes, the signed one as signed_error. Sphere studies
// add the mesh's deficits; shell_inflation its discrete-geometry figures (studies.hpp).
json point_json(const StudyPoint& p) {
  json j = {{"l_fea", p.l_fea},
            {"value", p.value},
            {"relative_error", std::abs(p.relative_error())},
            {"signed_error", p.relative_error()}};
  if (p.volume_deficit != 0 || p.area_deficit != 0) {
    j["volume_deficit"] = p.volume_deficit;
    j["area_deficit"] = p.area_deficit;
  }
  if (p.discrete_reference != 0) {
    j["discrete_reference"] = p.discrete_reference;
    j["discrete_relative_error"] = std::abs(p.discrete_relative_error());
    j["virtual_work_error"] = std::abs(p.virtual_work_error);
  }
  return j;
}

void add_study(json& metrics, const std::vector<StudyPoint>& pts, const std::string& what) {
  metrics["study"] = what;
  metrics["reference"] = pts.front().reference;
  metrics.update(point_json(pts.front()));
  if (pts.size() >= 2) {
    std::vector<double> h, e, ed;
    json levels = json::array();
    for (const auto& p : pts) {
      h.push_back(p.l_fea);
      e.push_back(p.relative_error());
      if (p.discrete_reference != 0) ed.push_back(p.discrete_relative_error());
      levels.push_back(point_json(p));
    }
    metrics["levels"] = levels;
    metrics["observed_order"] = observed_order(h, e);
    if (ed.size() == h.size()) metrics["discrete_observed_order"] = observed_order(h, ed);
  }
}

// The prescribed loads on nodes at `r` (3 x node count, lab frame) with surface `triangles`:
// [solid.load]'s uniform pressure and nodal forces, and the group loads when given, all times the
// history's factor at time t.
Eigen::Matrix3Xd nodal_loads(const Eigen::Matrix3Xd& r, const std::vector<std::array<int, 3>>& tris,
                             const CaseTable* load, const GroupLoads* groups, double t) {
  Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, r.cols());
  if (!load) return f;
  const double factor = history_factor(load, t), P = load->real("pressure") * factor;
  const auto& nodes = load->integers("nodal_force_nodes");
  const auto& nf = load->reals("nodal_force");
  if (P != 0)
    for (const auto& tri : tris) {
      Vec3 an = 0.5 * (r.col(tri[1]) - r.col(tri[0])).cross(r.col(tri[2]) - r.col(tri[0]));
      for (int k = 0; k < 3; ++k) f.col(tri[k]) += P * an / 3.0;
    }
  for (auto n : nodes)
    if (n >= 0 && n < r.cols()) f.col(n) += factor * Vec3(nf[0], nf[1], nf[2]);
  if (groups && !groups->empty()) f += groups->at(r, factor);
  return f;
}

/// Loads on every particle; the group loads on the particles of `grouped` (the first type).
std::vector<NodalForces> loads(const ParticleSystem& sys, const CaseTable* load, double t,
                               const GroupConditions* gc = nullptr,
                               const FeParticleType* grouped = nullptr) {
  std::vector<NodalForces> f(static_cast<std::size_t>(sys.size()));
  if (!load) return f;
  for (long p = 0; p < sys.size(); ++p) {
    const bool g = gc && grouped && sys.fe_type(p) == grouped;
    f[p].force = nodal_loads(sys.positions(p), sys.triangles(p), load, g ? &gc->loads : nullptr, t);
  }
  return f;
}

Eigen::VectorXd dof_vector(const Eigen::Matrix3Xd& f, int dofs_per_node) {
  Eigen::VectorXd F = Eigen::VectorXd::Zero(dofs_per_node * f.cols());
  for (long i = 0; i < f.cols(); ++i) F.segment<3>(dofs_per_node * i) = f.col(i);
  return F;
}

Vec3 mean_displacement(const Eigen::VectorXd& x, int dofs_per_node, const std::vector<int>& nodes) {
  Vec3 u = Vec3::Zero();
  for (int n : nodes) u += x.segment<3>(dofs_per_node * n);
  return nodes.empty() ? u : Vec3(u / static_cast<double>(nodes.size()));
}

json vec_json(const Vec3& v) {
  return json::array({v.x(), v.y(), v.z()});
}

/// The supports the groups give, scaled by the load factor at t = 0, or from solid.supports.
void fail_free_motions(const GroupConditions& gc, const std::vector<std::string>& motions) {
  std::string list;
  for (const auto& m : motions) list += (list.empty() ? "" : "; ") + m;
  gc.first_support->fail(
      "group", "and the other [[solid.support]] sections leave " + std::to_string(motions.size()) +
                   " rigid motion(s) free, so the static problem has no unique solution: " + list +
                   ". Hold more components or more groups (a clamp holds ux, uy, uz and, on a "
                   "shell, rx, ry, rz)");
}

coupling::RunResult run_static(coupling::RunContext& ctx, const TypeDescription& d) {
  const CaseTable& s = ctx.c.table("solid");
  const CaseTable* load = load_table(ctx.c);
  coupling::RunResult res;
  res.steps = 0;
  const Study study = study_of(s);
  const std::string verify = to_string(study);
  const CaseTable& t = ctx.c.tables("solid.type").front();
  std::vector<double> levels{t.real("l_fea")};
  for (double l : s.reals("refine_l_fea")) levels.push_back(l);
  const double P = load ? load->real("pressure") : 0.0;
  if (study == Study::ShellInflation || study == Study::PlateBending) {
    std::vector<StudyPoint> pts;
    for (double l : levels) {
      StudyPoint p;
      if (study == Study::ShellInflation)
        p = shell_inflation(t.real("radius"), l, d.shell, P, mesh_fit(t));
      else {
        int n = std::max(2, static_cast<int>(std::lround(t.real("side") / l)));
        n += n % 2;
        p = plate_bending(t.real("side"), n, d.shell, P);
      }
      char buf[400];
      std::snprintf(
          buf, sizeof buf,
          "%s at l_fea %.4g (%zu nodes, fit %s): %.6g, reference %.6g, relative error %.3e",
          verify.c_str(), p.l_fea, p.mesh.nodes, t.string("fit").c_str(), p.value, p.reference,
          p.relative_error());
      ctx.folder.log().info(buf);
      if (p.discrete_reference != 0) {
        std::snprintf(buf, sizeof buf,
                      "%s at l_fea %.4g: volume deficit %.3e, area deficit %.3e; discrete-geometry "
                      "prediction %.6g (FE relative to it %.3e); virtual-work identity misfit %.2e",
                      verify.c_str(), p.l_fea, p.volume_deficit, p.area_deficit,
                      p.discrete_reference, p.discrete_relative_error(), p.virtual_work_error);
        ctx.folder.log().info(buf);
      }
      pts.push_back(p);
    }
    add_study(res.metrics, pts, verify);
  }
  // The static solution of the first type as given, written like a transient output step.
  const FeParticleType& T = *d.fe;
  const GroupConditions gc = resolve_group_conditions(ctx.c, d.gmsh.get(), T.model());
  const double factor = history_factor(load, 0.0);
  std::vector<int> fixed;
  std::vector<double> values;
  const std::string sup = s.string("supports");
  if (!gc.held.empty()) {
    fixed = gc.held.dofs;
    for (double v : gc.held.values) values.push_back(factor * v);
    const auto motions = free_rigid_motions(T.model(), fixed);
    if (!motions.empty()) fail_free_motions(gc, motions);
  } else if (sup == "minimal")
    fixed = minimal_supports(T.model());
  else if (sup == "simply_supported_edges") {
    Eigen::AlignedBox3d box;
    for (const auto& x : T.model().nodes) box.extend(x);
    const int dpn = T.model().dofs_per_node();
    for (int i = 0; i < static_cast<int>(T.model().nodes.size()); ++i) {
      const Vec3& x = T.model().nodes[i];
      const double tol = 1e-9 * box.diagonal().norm();
      const bool ex =
          std::abs(x.x() - box.min().x()) < tol || std::abs(x.x() - box.max().x()) < tol;
      const bool ey =
          std::abs(x.y() - box.min().y()) < tol || std::abs(x.y() - box.max().y()) < tol;
      if (dpn == 6) fixed.insert(fixed.end(), {6 * i, 6 * i + 1, 6 * i + 5});
      if (ex || ey) fixed.push_back(dpn * i + 2);
      if (ex && dpn == 6) fixed.push_back(6 * i + 3);
      if (ey && dpn == 6) fixed.push_back(6 * i + 4);
    }
    std::sort(fixed.begin(), fixed.end());
    fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  }
  ParticleSystem sys(1, T.stepper().params().dt);
  sys.add_particle(sys.add_type(d.fe), {});
  std::vector<NodalForces> f = loads(sys, load, 0.0, &gc, d.fe.get());
  const int dpn = T.model().dofs_per_node();
  const Eigen::VectorXd F =
      f[0].force.size() ? dof_vector(f[0].force, dpn) : Eigen::VectorXd::Zero(T.model().dofs());
  StaticResult r = solve_static(T.K(), F, fixed, values);
  if (!r.ok()) {
    if (gc.first_support)
      gc.first_support->fail("group",
                             "and the other [[solid.support]] sections leave the static "
                             "problem singular (" +
                                 r.message + "): a mechanism; hold more components or groups");
    s.fail("supports", "leave the static problem singular (" + r.message +
                           "); use \"minimal\" for a free body");
  }
  sys.set_body_state(0, r.x, Eigen::VectorXd::Zero(r.x.size()));
  double umax = 0;
  for (long i = 0; i < static_cast<long>(T.model().nodes.size()); ++i)
    umax = std::max(umax, r.x.segment<3>(dpn * i).norm());
  res.metrics["max_displacement"] = umax;
  res.metrics["strain_energy"] = 0.5 * r.x.dot(T.K() * r.x);
  res.metrics["mesh"] = quality_json(d.quality);
  if (!gc.groups.empty()) {
    Vec3 applied = Vec3::Zero(), reaction = Vec3::Zero();
    for (long i = 0; i < f[0].force.cols(); ++i) applied += f[0].force.col(i);
    std::vector<int> all_nodes(T.model().nodes.size());
    for (std::size_t i = 0; i < all_nodes.size(); ++i) all_nodes[i] = static_cast<int>(i);
    reaction = reaction_force(T.K(), r.x, F, dpn, all_nodes, fixed);
    for (const auto& g : gc.groups) {
      json j = {{"kind", g.kind},
                {"nodes", g.nodes.size()},
                {"mean_displacement", vec_json(mean_displacement(r.x, dpn, g.nodes))}};
      if (g.support) j["reaction"] = vec_json(reaction_force(T.K(), r.x, F, dpn, g.nodes, fixed));
      res.metrics["groups"][g.name] = j;
    }
    // Equilibrium: the supports' reactions balance the applied load (round-off of the solve).
    res.metrics["applied_force"] = vec_json(applied);
    res.metrics["reaction_force"] = vec_json(reaction);
  }
  SurfaceWriter(ctx.folder.dir()).write(sys, 0, f);
  return res;
}

coupling::RunResult run_modal(coupling::RunContext& ctx,
                              const std::vector<TypeDescription>& types) {
  const CaseTable& s = ctx.c.table("solid");
  coupling::RunResult res;
  res.steps = 0;
  NewmarkParams p{s.real("dt"), s.real("newmark_beta"), s.real("newmark_gamma")};
  for (const auto& d : types) {
    if (!d.fe) continue;
    json j = modal_json(*d.fe, p, ctx.folder.log(), nullptr);
    j["mesh"] = quality_json(d.quality);
    res.metrics["types"][d.name] = j;
  }
  if (study_of(s) == Study::ShellBreathing) {
    const CaseTable& t = ctx.c.tables("solid.type").front();
    std::vector<double> levels{t.real("l_fea")};
    for (double l : s.reals("refine_l_fea")) levels.push_back(l);
    std::vector<StudyPoint> modal, transient;
    for (std::size_t k = 0; k < levels.size(); ++k) {
      BreathingResult b = shell_breathing(t.real("radius"), levels[k], types.front().shell,
                                          mesh_fit(t), s.real("breathing_steps_per_period"),
                                          s.real("breathing_periods"), k == 0);
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "breathing at l_fea %.4g: modal period %.6g, transient %.6g, reference %.6g",
                    b.modal.l_fea, b.modal.value, b.transient.value, b.modal.reference);
      ctx.folder.log().info(buf);
      modal.push_back(b.modal);
      if (k == 0) transient.push_back(b.transient);
    }
    add_study(res.metrics, modal, "shell_breathing");
    res.metrics["period_modal"] = modal.front().value;
    res.metrics["period_transient"] = transient.front().value;
    res.metrics["relative_error_modal"] = std::abs(modal.front().relative_error());
    res.metrics["relative_error_transient"] = std::abs(transient.front().relative_error());
    res.metrics["relative_error"] = std::max(std::abs(modal.front().relative_error()),
                                             std::abs(transient.front().relative_error()));
  }
  return res;
}

// A transient run of the first type's mesh held by [[solid.support]]: one structure in the lab
// frame (constrained_newmark.hpp), the loads at each step's end (Newmark's F_{t+dt}; a pressure
// on the geometry at the step's start). Each named group's mean displacement goes to groups.csv
// per step and its last value and range to summary.json.
coupling::RunResult run_supported_transient(coupling::RunContext& ctx, const TypeDescription& d,
                                            const GroupConditions& gc) {
  const CaseTable* load = load_table(ctx.c);
  const FeParticleType& T = *d.fe;
  const int dpn = T.model().dofs_per_node();
  ConstrainedNewmark nm(T.K(), T.M(), T.options().damping, T.options().newmark, T.options().solver,
                        gc.held);
  if (nm.status() != SolverStatus::Ok)
    gc.first_support->fail("group", "and the other supports leave K' singular (" + nm.message() +
                                        "); check the mesh and the supports");
  ParticleSystem sys(1, nm.dt());  // holds the state for the writer; not stepped
  sys.add_particle(sys.add_type(d.fe), {});
  auto forces = [&](double t) {
    std::vector<NodalForces> f(1);
    f[0].force = nodal_loads(sys.positions(0), sys.triangles(0), load, &gc.loads, t);
    return f;
  };
  coupling::RunResult res;
  res.metrics["types"][d.name] = {{"mesh", quality_json(d.quality)}};
  std::ofstream csv(ctx.folder.dir() / "groups.csv");
  csv << "time";
  for (const auto& g : gc.groups)
    csv << "," << g.name << "_ux," << g.name << "_uy," << g.name << "_uz";
  csv << "\n";
  std::vector<Vec3> lo(gc.groups.size(), Vec3::Constant(HUGE_VAL)),
      hi(gc.groups.size(), Vec3::Constant(-HUGE_VAL));
  auto record = [&]() {
    csv << nm.time();
    for (std::size_t k = 0; k < gc.groups.size(); ++k) {
      const Vec3 u = mean_displacement(nm.displacement(), dpn, gc.groups[k].nodes);
      lo[k] = lo[k].cwiseMin(u);
      hi[k] = hi[k].cwiseMax(u);
      csv << "," << u.x() << "," << u.y() << "," << u.z();
    }
    csv << "\n";
  };
  std::vector<NodalForces> f = forces(0.0);
  nm.start(dof_vector(f[0].force, dpn), history_factor(load, 0.0));
  sys.set_body_state(0, nm.displacement(), nm.velocity());
  const long interval = ctx.c.has("output") ? ctx.c.table("output").integer("interval") : 0;
  SurfaceWriter writer(ctx.folder.dir());
  writer.write(sys, 0, f);
  record();
  long step = 0;
  for (; step < ctx.steps && !ctx.interrupted; ++step) {
    const double t1 = nm.time() + nm.dt();
    f = forces(t1);
    const Eigen::VectorXd last = nm.displacement(), last_v = nm.velocity();
    nm.step(dof_vector(f[0].force, dpn), history_factor(load, t1));
    if (!nm.displacement().allFinite() || !nm.velocity().allFinite()) {
      sys.set_body_state(0, last, last_v);
      writer.write(sys, step, f);
      throw coupling::NumericalInstability(
          "non-finite displacement", step + 1, "the supported structure",
          "the solid state is no longer finite; last good state written for step " +
              std::to_string(step) + " (lower solid.dt, or use newmark_beta = 0.25)");
    }
    sys.set_body_state(0, nm.displacement(), nm.velocity());
    record();
    ctx.status.update(step + 1);
    if (interval > 0 && (step + 1) % interval == 0) writer.write(sys, step + 1, f);
  }
  if (interval == 0 || step % interval != 0) writer.write(sys, step, f);
  res.steps = step;
  res.status = ctx.interrupted ? "interrupted" : "ok";
  res.metrics["time"] = nm.time();
  const Eigen::VectorXd& x = nm.displacement();
  const Eigen::VectorXd& v = nm.velocity();
  res.metrics["strain_energy"] = 0.5 * x.dot(T.K() * x);
  res.metrics["kinetic_energy"] = 0.5 * v.dot(T.M() * v);
  double umax = 0;
  for (long i = 0; i < static_cast<long>(T.model().nodes.size()); ++i)
    umax = std::max(umax, x.segment<3>(dpn * i).norm());
  res.metrics["max_displacement"] = umax;
  for (std::size_t k = 0; k < gc.groups.size(); ++k) {
    const auto& g = gc.groups[k];
    res.metrics["groups"][g.name] = {
        {"kind", g.kind},
        {"nodes", g.nodes.size()},
        {"mean_displacement", vec_json(mean_displacement(x, dpn, g.nodes))},
        {"mean_displacement_min", vec_json(lo[k])},
        {"mean_displacement_max", vec_json(hi[k])}};
  }
  return res;
}

coupling::RunResult run_transient(coupling::RunContext& ctx,
                                  const std::vector<TypeDescription>& types) {
  const CaseTable& s = ctx.c.table("solid");
  const CaseTable* load = load_table(ctx.c);
  const TypeDescription& first = types.front();
  const GroupConditions gc =
      first.fe ? resolve_group_conditions(ctx.c, first.gmsh.get(), first.fe->model())
               : GroupConditions{};
  if (!gc.held.empty()) return run_supported_transient(ctx, first, gc);
  int threads = static_cast<int>(s.integer("threads"));
  if (threads == 0) threads = omp_get_max_threads();
  ParticleSystem sys(threads, s.real("dt"));
  std::map<std::string, int> ids;
  NewmarkParams p{s.real("dt"), s.real("newmark_beta"), s.real("newmark_gamma")};
  coupling::RunResult res;
  for (const auto& d : types) {
    ids[d.name] = d.fe ? sys.add_type(d.fe) : sys.add_type(*d.rigid);
    json j = {{"mesh", quality_json(d.quality)}};
    if (d.fe) j["modal"] = modal_json(*d.fe, p, ctx.folder.log(), nullptr);
    res.metrics["types"][d.name] = j;
  }
  std::vector<double> masses;  // per particle, for the momentum scales below
  for (const auto& pt : explicit_particles(ctx.c)) {
    sys.add_particle(ids.at(pt.type), pt.init);
    for (const auto& d : types)
      if (d.name == pt.type) masses.push_back(d.fe ? d.fe->frame_fit().total : d.rigid->mass);
  }
  // Start values of what a free particle keeps: a load with no net force and torque (a pressure
  // on a closed surface, a self-equilibrated set of nodal forces) leaves linear momentum,
  // angular momentum and the centre's uniform motion unchanged (both are integrated states of
  // ParticleSystem, so exactly, up to round-off). Scales: m u_max and m u_max a, u_max the
  // fastest node at the start, a the largest node distance from the centre.
  struct Start {
    Vec3 P, L, centre;
    double p_scale, l_scale;
  };
  std::vector<Start> start;
  for (long q = 0; q < sys.size(); ++q) {
    const Eigen::Matrix3Xd r = sys.positions(q), u = sys.velocities(q);
    const Vec3 c = sys.pose(q).centre;
    double umax = 0, a = 0;
    for (long i = 0; i < r.cols(); ++i) {
      umax = std::max(umax, u.col(i).norm());
      a = std::max(a, (r.col(i) - c).norm());
    }
    const double m = masses[static_cast<std::size_t>(q)];
    start.push_back({sys.linear_momentum(q), sys.angular_momentum(q), c, m * umax, m * umax * a});
  }
  const long interval = ctx.c.has("output") ? ctx.c.table("output").integer("interval") : 0;
  SurfaceWriter writer(ctx.folder.dir());
  std::vector<NodalForces> f = loads(sys, load, 0.0, &gc, first.fe.get());
  writer.write(sys, 0, f);
  ParticleSystem last_good = sys;
  long step = 0;
  for (; step < ctx.steps && !ctx.interrupted; ++step) {
    f = loads(sys, load, sys.time(), &gc, first.fe.get());
    sys.step(f);
    for (long q = 0; q < sys.size(); ++q) {
      const double e = sys.strain_energy(q) + sys.kinetic_energy(q);
      const Pose pose = sys.pose(q);
      if (!std::isfinite(e) || !pose.centre.allFinite()) {
        writer.write(last_good, step, f);
        throw coupling::NumericalInstability(
            "non-finite energy", step + 1, "particle " + std::to_string(q),
            "the solid state is no longer finite; last good state written for step " +
                std::to_string(step) + " (lower solid.dt, or use newmark_beta = 0.25)");
      }
      const Eigen::VectorXd x = sys.body_displacement(q);
      const double size = sys.fe_type(q) ? sys.fe_type(q)->frame_fit().rms_radius() : 1.0;
      if (x.size() && x.cwiseAbs().maxCoeff() > s.real("max_deformation") * size) {
        writer.write(last_good, step, f);
        throw coupling::NumericalInstability(
            "deformation too large", step + 1, "particle " + std::to_string(q),
            "a body-frame displacement exceeds solid.max_deformation times the particle's size: "
            "the "
            "small-deformation model of section 2.2 no longer holds (or the integration is "
            "unstable); last good state written");
      }
    }
    last_good = sys;
    ctx.status.update(step + 1);
    if (interval > 0 && (step + 1) % interval == 0) writer.write(sys, step + 1, f);
  }
  if (interval == 0 || step % interval != 0) writer.write(sys, step, f);
  res.steps = step;
  res.status = ctx.interrupted ? "interrupted" : "ok";
  res.metrics["time"] = sys.time();
  json parts = json::array();
  double worst_p = 0, worst_l = 0, worst_c = 0;
  // Net load of the last step's forces (zero for a self-equilibrated load): the momenta are only
  // expected to stay if it is.
  double worst_net = 0;
  for (long q = 0; q < sys.size(); ++q) {
    Pose pose = sys.pose(q);
    Vec3 P = sys.linear_momentum(q), L = sys.angular_momentum(q);
    const Start& s0 = start[static_cast<std::size_t>(q)];
    const double m = masses[static_cast<std::size_t>(q)];
    const double dp = s0.p_scale > 0 ? (P - s0.P).norm() / s0.p_scale : (P - s0.P).norm();
    const double dl = s0.l_scale > 0 ? (L - s0.L).norm() / s0.l_scale : (L - s0.L).norm();
    // Centre against uniform motion at the start momentum, relative to the distance travelled
    // by the fastest node (or absolute for a particle at rest).
    const Vec3 c_free = s0.centre + s0.P / m * sys.time();
    const double travel = s0.p_scale / m * sys.time();
    const double dc =
        travel > 0 ? (pose.centre - c_free).norm() / travel : (pose.centre - c_free).norm();
    worst_p = std::max(worst_p, dp);
    worst_l = std::max(worst_l, dl);
    worst_c = std::max(worst_c, dc);
    Vec3 F = Vec3::Zero();
    double fsum = 0;
    const NodalForces& fq = f[static_cast<std::size_t>(q)];
    for (long i = 0; i < fq.force.cols(); ++i) {
      F += fq.force.col(i);
      fsum += fq.force.col(i).norm();
    }
    if (fsum > 0) worst_net = std::max(worst_net, F.norm() / fsum);
    parts.push_back({{"centre", {pose.centre.x(), pose.centre.y(), pose.centre.z()}},
                     {"kinetic_energy", sys.kinetic_energy(q)},
                     {"strain_energy", sys.strain_energy(q)},
                     {"linear_momentum", {P.x(), P.y(), P.z()}},
                     {"angular_momentum", {L.x(), L.y(), L.z()}},
                     {"linear_momentum_start", {s0.P.x(), s0.P.y(), s0.P.z()}},
                     {"angular_momentum_start", {s0.L.x(), s0.L.y(), s0.L.z()}},
                     {"momentum_scale", s0.p_scale},
                     {"angular_momentum_scale", s0.l_scale},
                     {"linear_momentum_change", dp},
                     {"angular_momentum_change", dl},
                     {"centre_drift", dc}});
  }
  res.metrics["particles"] = parts;
  // Largest of the per-particle changes, relative to the scales above (see the case files).
  res.metrics["linear_momentum_change"] = worst_p;
  res.metrics["angular_momentum_change"] = worst_l;
  res.metrics["centre_drift"] = worst_c;
  res.metrics["net_force_over_load"] = worst_net;
  res.metrics["momentum_change_meaning"] =
      "per particle |P - P_start| / (m u_max), |L - L_start| / (m u_max a) (L about the lab "
      "origin), |c - c_start - P_start t / m| / (u_max t); u_max the fastest node and a the "
      "largest node distance from the centre at the start; the largest over the particles. A load "
      "with no net force or torque (net_force_over_load: |sum f| / sum |f| of the last step) "
      "leaves all three at round-off.";
  return res;
}

}  // namespace

coupling::RunResult run_solid(coupling::RunContext& ctx) {
  const CaseTable& s = ctx.c.table("solid");
  if (coupling::protocol::is_coupled_case(ctx.c)) return run_solid_coupled(ctx);
  if (!ctx.options.channel.empty() || ctx.options.replay || ctx.options.restart)
    throw coupling::InputError(
        "--channel, --replay and --restart need a coupled case (with [fluid]); a standalone solid "
        "case runs from its prescribed loads");
  const std::filesystem::path dir = ctx.c.path().parent_path();
  std::vector<TypeDescription> types;
  for (const auto& t : ctx.c.tables("solid.type")) {
    types.push_back(build_type(t, s, dir));
    ctx.folder.log().info("type " + types.back().name + " (" + to_string(types.back().kind) + ", " +
                          to_string(types.back().shape) + "): " + describe(types.back().quality));
    if (types.back().kind == TypeKind::Shell)
      ctx.folder.log().info("type " + types.back().name +
                            ": shell E = " + std::to_string(types.back().shell.material.E) +
                            ", thickness = " + std::to_string(types.back().shell.thickness));
  }
  const Analysis analysis = analysis_of(s);
  if (analysis == Analysis::Static) return run_static(ctx, types.front());
  if (analysis == Analysis::Modal) return run_modal(ctx, types);
  return run_transient(ctx, types);
}

}  // namespace lbfea::solid
