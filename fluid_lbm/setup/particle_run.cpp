#include "fluid_lbm/setup/particle_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>

#include "coupling_protocol/io/surface_series.hpp"
#include "coupling_protocol/units/lattice_units.hpp"
#include "fluid_lbm/analytic/sphere_drag.hpp"
#include "fluid_lbm/io/field_output.hpp"
#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/particle/prescribed_particle.hpp"
#include "fluid_lbm/setup/approach_check.hpp"
#include "fluid_lbm/setup/fluid_case.hpp"
#include "fluid_lbm/setup/particle_case.hpp"
#include "fluid_lbm/setup/prescribed_contact.hpp"
#include "fluid_lbm/setup/stability_check.hpp"

namespace lbfea::fluid {
namespace {

using Vec = std::array<double, 3>;

/// Particle surfaces (nodes, triangles, nodal link forces) through the shared surface writer
/// (coupling_protocol/io/surface_series.hpp): particles_<step>.h5 and particles.xmf, which
/// ParaView opens beside fields.xmf.
class ParticleOutput {
 public:
  explicit ParticleOutput(std::filesystem::path dir)
      : series_(std::move(dir), "particles", "particles") {}
  void write(long step, const std::vector<SurfaceState>& s,
             const std::vector<std::vector<double>>& forces) {
    coupling::io::SurfaceFrame frame(step, double(step), {"velocity", "link_force"});
    for (std::size_t p = 0; p < s.size(); ++p)
      frame.add_particle(std::int32_t(p), s[p].xyz, s[p].triangles, {s[p].velocity, forces[p]});
    series_.write(frame);
  }

 private:
  coupling::io::SurfaceSeries series_;
};

/// The particle's surface: an icosphere or a geodesic sphere, scaled about its centre to enclose
/// 4/3 pi R^3 when fit_volume is set.
TriangleMesh sphere_mesh(const ParticleSetup& p) {
  TriangleMesh m = p.mesh_frequency > 0 ? geodesic_sphere(p.mesh_frequency, p.radius, p.centre)
                                        : icosphere(p.mesh_level, p.radius, p.centre);
  if (!p.fit_volume) return m;
  const double s =
      std::cbrt(4.0 / 3.0 * std::numbers::pi * p.radius * p.radius * p.radius / m.volume());
  for (std::size_t i = 0; i < m.xyz.size(); ++i)
    m.xyz[i] = p.centre[i % 3] + s * (m.xyz[i] - p.centre[i % 3]);
  return m;
}

/// What analytic = "periodic_sphere_drag" reads from the run.
struct DragInputs {
  Vec force_mean, superficial_momentum, particle_velocity;
  double fluid_mass = 0.0, radius = 0.0;
  std::int64_t enclosed = 0;  ///< nodes inside the sphere
};

/// analytic = "periodic_sphere_drag": the drag factor of the array against K(phi).
void report_periodic_drag(const FluidSetup& setup, const DragInputs& in, nlohmann::json& m) {
  const Grid& g = setup.params.grid;
  const double volume = double(g.interior_nodes());
  // Along the body force: the momentum-exchange drag F_ME, the superficial velocity relative to
  // the sphere U = (P - M U_p) / V, and the drag factor of the pressure-driven array,
  // K = F_ME V_cell / (V_fluid 6 pi mu a U) with mu = rho0 nu (analytic/sphere_drag.hpp says why
  // V_cell / V_fluid), against K(phi) at the nominal (mesh) radius.
  const Vec& gf = setup.params.body_force;
  const double gn = std::sqrt(gf[0] * gf[0] + gf[1] * gf[1] + gf[2] * gf[2]);
  const Vec e{gf[0] / gn, gf[1] / gn, gf[2] / gn};
  const Vec& up = in.particle_velocity;
  double F = 0.0, Urel = 0.0;
  for (int a = 0; a < 3; ++a) {
    F += in.force_mean[a] * e[a];
    Urel += (in.superficial_momentum[a] - in.fluid_mass / volume * up[a]) * e[a];
  }
  const double a = in.radius, nu = setup.nu();
  const double phi = analytic::sphere_fraction(a, g.nx, g.ny, g.nz);
  const double fluid_volume = double(g.interior_nodes() - in.enclosed);
  const double K = analytic::periodic_drag_factor(F, fluid_volume, volume, nu, a, Urel);
  const double Kref = analytic::periodic_array_k(phi);
  const double F_balance = gn * fluid_volume;
  const double drag_pressure_driven = F * volume / fluid_volume;
  const double ah = analytic::hydrodynamic_radius(K, a, g.nx, g.ny, g.nz);
  m["analytic"] = "periodic_sphere_drag";
  m["solid_fraction"] = phi;
  m["solid_fraction_lattice"] = 1.0 - fluid_volume / volume;
  m["reference"] = Kref;
  m["reference_meaning"] =
      "K(solid_fraction) of the simple cubic array: Zick & Homsy (1982) Table 2, Sangani & "
      "Acrivos (1982) series up to phi = 0.125 (analytic/sphere_drag.hpp), nominal radius; "
      "relative_error = |drag_factor - reference| / reference";
  m["drag_factor"] = K;
  m["drag_factor_definition"] =
      "K = F / (6 pi mu a U): F = G V_cell, the sphere's force when a mean pressure gradient G "
      "(= the body force per unit fluid volume) drives the array, measured as "
      "drag_momentum_exchange x V_cell / V_fluid; U the superficial velocity; a the mesh radius";
  m["relative_error"] = std::abs(K - Kref) / Kref;
  m["drag_momentum_exchange"] = F;
  m["drag_pressure_driven"] = drag_pressure_driven;
  m["drag_force_balance"] = F_balance;
  m["force_balance_error"] = std::abs(F - F_balance) / F_balance;
  m["superficial_velocity"] = Urel;
  m["hydrodynamic_radius"] = ah;
  m["hydrodynamic_radius_minus_mesh_radius"] = ah - a;
}

}  // namespace

coupling::RunResult run_fluid_particles(coupling::RunContext& ctx) {
  const FluidSetup setup = read_fluid_case(ctx.c);
  const std::vector<ParticleSetup> parts = read_particles(ctx.c);
  if (setup.threads > 0) omp_set_num_threads(setup.threads);
  auto solver = FluidSolver::create(setup.params, setup.precision);
  const Grid& g = setup.params.grid;
  const double volume = double(g.interior_nodes());

  std::vector<ParticleSpec> specs;
  std::vector<PrescribedParticle> moving;
  for (const auto& p : parts) {
    specs.push_back(p.spec);
    moving.emplace_back(sphere_mesh(p), p.centre, p.prescribed ? p.velocity : Vec{0, 0, 0},
                        p.prescribed ? p.angular_velocity : Vec{0, 0, 0});
  }
  bool any_moves = false;
  for (const auto& m : moving) any_moves = any_moves || m.moves();
  ParticleBoundary boundary(setup.params, specs);
  PrescribedContact contact(ctx.c, setup.params, parts, moving);
  boundary.allow_close_surfaces(contact.enabled());
  std::optional<ApproachCheck> approach;
  if (setup.analytic == "approaching_spheres" || setup.analytic == "sphere_wall_approach")
    approach.emplace(setup.analytic, parts, coupling::units::dynamic_viscosity(setup.params.tau),
                     double(g.ny),
                     coupling::contact::read_contact(ctx.c).cutoff_over_radius * parts[0].radius);
  std::vector<SurfaceState> surfaces;
  for (auto& m : moving) surfaces.push_back(m.at(0.0));
  const BoundaryUpdate first = boundary.update(*solver, surfaces);

  // Initial state: the case's initial field; membrane interiors at their interior_density.
  std::vector<double> rho_inside(std::size_t(g.interior_nodes()), 0.0);
  for (std::size_t p = 0; p < parts.size(); ++p)
    if (parts[p].spec.kind == ParticleKind::Membrane)
      for (std::int64_t k : boundary.enclosed(p))
        rho_inside[std::size_t(k)] = parts[p].interior_density;
  const InitialField base = setup.initial_field();
  solver->initialize([&](int x, int y, int z) {
    NodeState s = base(x, y, z);
    const double r = rho_inside[std::size_t(x + std::int64_t(g.nx) * (y + std::int64_t(g.ny) * z))];
    if (r > 0.0) s.rho = r;
    return s;
  });

  FieldOutput out(ctx.folder.dir());
  ParticleOutput pout(ctx.folder.dir());
  const long interval = ctx.c.has("output") ? ctx.c.table("output").integer("interval") : 0;
  const long steps = ctx.steps, check_every = setup.check_interval;
  const long window = std::max(1L, ctx.c.table("fluid").integer("force_average_steps") > 0
                                       ? long(ctx.c.table("fluid").integer("force_average_steps"))
                                       : steps / 10);
  const long window_start = std::max(0L, steps - window);
  ctx.folder.log().info("fluid " + std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" +
                        std::to_string(g.nz) + " with " + std::to_string(parts.size()) +
                        " particle(s), " + std::to_string(first.links) + " links, " +
                        std::to_string(omp_get_max_threads()) + " threads");

  std::vector<std::vector<double>> nodal(parts.size());
  auto write_particles = [&](long step) {
    for (std::size_t p = 0; p < parts.size(); ++p)
      boundary.nodal_forces(*solver, p, surfaces[p], Spreading::Linear, 0.0, nodal[p]);
    pout.write(step, surfaces, nodal);
  };

  const Diagnostics d0 = solver->diagnose();
  Diagnostics d = d0;
  auto check = [&] {
    d = solver->diagnose();
    check_stability(
        d,
        {boundary.expected_mass(d0.mass), d0.mass,
         "fluid mass off its bookkeeping (initial + refilled - covered + moved by the links)"},
        setup, *solver, out, ctx.folder.log());
  };
  check();
  if (interval > 0) {
    out.write(*solver);
    write_particles(0);
  }

  struct Sum {
    Vec force{0, 0, 0}, torque{0, 0, 0};
    long n = 0;
  };
  std::vector<Sum> mean(parts.size());
  std::vector<ParticleLoad> last(parts.size());
  std::vector<nlohmann::json> history(parts.size(), nlohmann::json::array());
  Vec momentum_sum{0, 0, 0};
  double mass_sum = 0.0;
  long momentum_samples = 0;
  const long sample_every = std::max(1L, window / 50);
  std::int64_t unmatched = first.unmatched, links_min = first.links, links_max = first.links;
  // Enclosed (inside-flagged) nodes per particle, every step: one lattice node per unit volume, so
  // the count follows the mesh volume up to the lattice-point discrepancy of the shape.
  std::vector<std::int64_t> enclosed_min(parts.size()), enclosed_max(parts.size());
  for (std::size_t p = 0; p < parts.size(); ++p)
    enclosed_min[p] = enclosed_max[p] = std::int64_t(boundary.enclosed(p).size());
  double step_seconds = 0.0;
  std::string status = "ok";
  for (long t = 0; t < steps; ++t) {
    if (ctx.interrupted) {
      status = "interrupted";
      break;
    }
    const auto start = std::chrono::steady_clock::now();
    if (any_moves && t > 0) {
      for (std::size_t p = 0; p < moving.size(); ++p) surfaces[p] = moving[p].at(double(t));
      const BoundaryUpdate u = boundary.update(*solver, surfaces);
      unmatched += u.unmatched;
      links_min = std::min(links_min, u.links);
      links_max = std::max(links_max, u.links);
      for (std::size_t p = 0; p < parts.size(); ++p) {
        const auto n = std::int64_t(boundary.enclosed(p).size());
        enclosed_min[p] = std::min(enclosed_min[p], n);
        enclosed_max[p] = std::max(enclosed_max[p], n);
      }
    }
    solver->advance(1);
    boundary.stepped();
    step_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    contact.evaluate(double(t + 1), t + 1);
    for (std::size_t p = 0; p < parts.size(); ++p) {
      last[p] = boundary.load(*solver, p, moving[p].centre(double(t)));
      if (approach && p == 0) approach->record(t, last[p].force, contact.force(0));
      if (t >= window_start) {
        for (int a = 0; a < 3; ++a) {
          mean[p].force[a] += last[p].force[a];
          mean[p].torque[a] += last[p].torque[a];
        }
        ++mean[p].n;
      }
    }
    const long done = t + 1;
    if (t >= window_start && (done - window_start) % sample_every == 0) {
      const Diagnostics s = solver->diagnose();
      for (int a = 0; a < 3; ++a) momentum_sum[a] += s.momentum[a];
      mass_sum += s.mass;
      ++momentum_samples;
    }
    ctx.status.update(done);
    if (done % check_every == 0 || done == steps) {
      check();
      for (std::size_t p = 0; p < parts.size(); ++p)
        history[p].push_back({done, last[p].force[0], last[p].force[1], last[p].force[2],
                              last[p].normal, boundary.enclosed(p).size()});
    }
    if (interval > 0 && done % interval == 0) {
      out.write(*solver);
      write_particles(done);
    }
  }
  if (interval == 0 || solver->time() % interval != 0) {
    out.write(*solver);
    write_particles(solver->time());
  }

  coupling::RunResult r;
  r.steps = solver->time();
  r.status = status;
  auto& m = r.metrics;
  m["mlups"] = step_seconds > 0 ? volume * double(r.steps) / step_seconds / 1e6 : 0.0;
  m["threads"] = omp_get_max_threads();
  m["mass"] = d.mass;
  m["mass_added"] = boundary.mass_added();
  m["mass_removed"] = boundary.mass_removed();
  m["mass_by_links"] = boundary.mass_by_links();
  m["mass_bookkeeping_error"] = (d.mass - boundary.expected_mass(d0.mass)) / d0.mass;
  m["unmatched_links"] = unmatched;
  m["links_range"] = {links_min, links_max};
  m["max_mach"] = d.max_mach;
  m["nu"] = setup.nu();
  m["force_average_window"] = {window_start, r.steps};
  m["force_convention"] =
      "force BY the fluid ON the particle, sum of link momentum exchanges (2.13), lattice units";
  Vec U{0, 0, 0};
  for (int a = 0; a < 3; ++a)
    U[a] = momentum_samples > 0 ? momentum_sum[a] / momentum_samples / volume : 0.0;
  const double fluid_mass = momentum_samples > 0 ? mass_sum / momentum_samples : d.mass;
  m["superficial_momentum"] = U;
  nlohmann::json plist = nlohmann::json::array();
  std::vector<Vec> fmean(parts.size());
  double enclosed_worst = 0.0;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const auto& ref = moving[p].reference();
    const double V = ref.volume();
    const double dev =
        std::max(std::abs(double(enclosed_min[p]) - V), std::abs(double(enclosed_max[p]) - V)) / V;
    enclosed_worst = std::max(enclosed_worst, dev);
    for (int a = 0; a < 3; ++a) fmean[p][a] = mean[p].n > 0 ? mean[p].force[a] / mean[p].n : 0.0;
    Vec tmean{0, 0, 0};
    for (int a = 0; a < 3; ++a) tmean[a] = mean[p].n > 0 ? mean[p].torque[a] / mean[p].n : 0.0;
    plist.push_back({{"kind", parts[p].spec.kind == ParticleKind::Solid ? "solid" : "membrane"},
                     {"force", last[p].force},
                     {"torque", last[p].torque},
                     {"force_mean", fmean[p]},
                     {"torque_mean", tmean},
                     {"normal_force", last[p].normal},
                     {"links", last[p].links},
                     {"contact_force", contact.force(p)},
                     {"enclosed_nodes", boundary.enclosed(p).size()},
                     {"enclosed_nodes_range", {enclosed_min[p], enclosed_max[p]}},
                     {"enclosed_vs_mesh_volume", dev},
                     {"mesh_volume", ref.volume()},
                     {"mesh_area", ref.area()},
                     {"mesh_edge", ref.mean_edge_length()},
                     {"centre", moving[p].centre(double(r.steps))},
                     {"history_columns", {"step", "fx", "fy", "fz", "normal", "enclosed_nodes"}},
                     {"history", history[p]}});
  }
  m["particles"] = plist;
  m["near_contact"] = contact.report();
  if (approach) approach->finish(m, ctx.folder.dir());
  m["enclosed_vs_mesh_volume"] = enclosed_worst;
  m["enclosed_vs_mesh_volume_meaning"] =
      "max over particles and steps of |enclosed nodes - mesh volume| / mesh volume (one lattice "
      "node "
      "per unit volume)";

  if (status == "ok" && setup.analytic == "periodic_sphere_drag")
    report_periodic_drag(setup,
                         {fmean[0], U, moving[0].velocity(), fluid_mass, parts[0].radius,
                          std::int64_t(boundary.enclosed(0).size())},
                         m);
  if (status == "ok" && setup.analytic == "membrane_pressure") {
    // A fixed membrane holding a denser interior at rest: the outward force is Delta p x area.
    const double dp = (parts[0].interior_density - 1.0) * d3q19::cs2;
    const double area = moving[0].reference().area();
    m["analytic"] = "membrane_pressure";
    m["reference"] = dp * area;
    m["reference_meaning"] =
        "c_s^2 (interior_density - 1) x mesh area; relative_error = |outward link force - "
        "reference| / reference";
    m["relative_error"] = std::abs(last[0].normal - dp * area) / std::abs(dp * area);
    m["net_force_over_normal"] =
        std::sqrt(last[0].force[0] * last[0].force[0] + last[0].force[1] * last[0].force[1] +
                  last[0].force[2] * last[0].force[2]) /
        std::abs(last[0].normal);
  }
  ctx.folder.log().info("done: " + m.dump().substr(0, 2000));
  return r;
}

}  // namespace lbfea::fluid
