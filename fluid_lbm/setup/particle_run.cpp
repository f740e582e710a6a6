#include "fluid_lbm/setup/particle_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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

/// The case's solver, on setup.threads threads when it names them.
std::unique_ptr<FluidSolver> create_solver(const FluidSetup& setup) {
  if (setup.threads > 0) omp_set_num_threads(setup.threads);
  return FluidSolver::create(setup.params, setup.precision);
}

std::vector<ParticleSpec> specs_of(const std::vector<ParticleSetup>& parts) {
  std::vector<ParticleSpec> specs;
  for (const auto& p : parts) specs.push_back(p.spec);
  return specs;
}

std::vector<PrescribedParticle> motions_of(const std::vector<ParticleSetup>& parts) {
  std::vector<PrescribedParticle> moving;
  for (const auto& p : parts)
    moving.emplace_back(sphere_mesh(p), p.centre, p.prescribed ? p.velocity : Vec{0, 0, 0},
                        p.prescribed ? p.angular_velocity : Vec{0, 0, 0});
  return moving;
}

/// A fluid run with prescribed particles: the solver and the particles' boundary, stepped one
/// lattice step at a time, and the figures the summary reports (loads averaged over the last
/// window, the superficial momentum, the links and enclosed nodes over the run).
class PrescribedRun {
 public:
  explicit PrescribedRun(coupling::RunContext& ctx);
  long steps() const { return steps_; }
  /// One lattice step t -> t + 1: the surfaces moved, the step, the loads and the samples.
  void step(long t);
  /// The last output and the summary's metrics.
  coupling::RunResult finish(const std::string& status);

 private:
  struct Sum {
    Vec force{0, 0, 0}, torque{0, 0, 0};
    long n = 0;
  };
  void initialize_fluid();
  void write_particles(long step);
  void check();
  void track(const BoundaryUpdate& u);
  void take_loads(long t);
  nlohmann::json particle_report(std::size_t p, const Vec& fmean, double& enclosed_dev) const;
  void report_analytic(nlohmann::json& m, const std::vector<Vec>& fmean, const Vec& U,
                       double fluid_mass) const;

  coupling::RunContext& ctx_;
  const FluidSetup setup_;
  const std::vector<ParticleSetup> parts_;
  std::unique_ptr<FluidSolver> solver_;
  const Grid g_;
  const double volume_;
  std::vector<PrescribedParticle> moving_;
  bool any_moves_ = false;
  ParticleBoundary boundary_;
  PrescribedContact contact_;
  std::optional<ApproachCheck> approach_;
  std::vector<SurfaceState> surfaces_;
  BoundaryUpdate first_;
  FieldOutput out_;
  ParticleOutput pout_;
  long interval_ = 0, steps_ = 0, check_every_ = 0, window_start_ = 0, sample_every_ = 1;
  std::vector<std::vector<double>> nodal_;
  Diagnostics d0_, d_;
  std::vector<Sum> mean_;
  std::vector<ParticleLoad> last_;
  std::vector<nlohmann::json> history_;
  Vec momentum_sum_{0, 0, 0};
  double mass_sum_ = 0.0;
  long momentum_samples_ = 0;
  std::int64_t unmatched_ = 0, links_min_ = 0, links_max_ = 0;
  // Enclosed (inside-flagged) nodes per particle, every step: one lattice node per unit volume, so
  // the count follows the mesh volume up to the lattice-point discrepancy of the shape.
  std::vector<std::int64_t> enclosed_min_, enclosed_max_;
  double step_seconds_ = 0.0;
};

PrescribedRun::PrescribedRun(coupling::RunContext& ctx)
    : ctx_(ctx),
      setup_(read_fluid_case(ctx.c)),
      parts_(read_particles(ctx.c)),
      solver_(create_solver(setup_)),
      g_(setup_.params.grid),
      volume_(double(g_.interior_nodes())),
      moving_(motions_of(parts_)),
      boundary_(setup_.params, specs_of(parts_)),
      contact_(ctx.c, setup_.params, parts_, moving_),
      out_(ctx.folder.dir()),
      pout_(ctx.folder.dir()) {
  for (const auto& m : moving_) any_moves_ = any_moves_ || m.moves();
  boundary_.allow_close_surfaces(contact_.enabled());
  if (setup_.analytic == "approaching_spheres" || setup_.analytic == "sphere_wall_approach")
    approach_.emplace(setup_.analytic, parts_,
                      coupling::units::dynamic_viscosity(setup_.params.tau), double(g_.ny),
                      coupling::contact::read_contact(ctx.c).cutoff_over_radius * parts_[0].radius);
  for (auto& m : moving_) surfaces_.push_back(m.at(0.0));
  first_ = boundary_.update(*solver_, surfaces_);
  initialize_fluid();

  interval_ = ctx.c.has("output") ? ctx.c.table("output").integer("interval") : 0;
  steps_ = ctx.steps;
  check_every_ = setup_.check_interval;
  const long window = std::max(1L, ctx.c.table("fluid").integer("force_average_steps") > 0
                                       ? long(ctx.c.table("fluid").integer("force_average_steps"))
                                       : steps_ / 10);
  window_start_ = std::max(0L, steps_ - window);
  sample_every_ = std::max(1L, window / 50);
  ctx.folder.log().info("fluid " + std::to_string(g_.nx) + "x" + std::to_string(g_.ny) + "x" +
                        std::to_string(g_.nz) + " with " + std::to_string(parts_.size()) +
                        " particle(s), " + std::to_string(first_.links) + " links, " +
                        std::to_string(omp_get_max_threads()) + " threads");

  nodal_.resize(parts_.size());
  d0_ = solver_->diagnose();
  d_ = d0_;
  check();
  if (interval_ > 0) {
    out_.write(*solver_);
    write_particles(0);
  }
  mean_.resize(parts_.size());
  last_.resize(parts_.size());
  history_.assign(parts_.size(), nlohmann::json::array());
  unmatched_ = first_.unmatched;
  links_min_ = links_max_ = first_.links;
  enclosed_min_.resize(parts_.size());
  enclosed_max_.resize(parts_.size());
  for (std::size_t p = 0; p < parts_.size(); ++p)
    enclosed_min_[p] = enclosed_max_[p] = std::int64_t(boundary_.enclosed(p).size());
}

/// The case's initial field; membrane interiors at their interior_density.
void PrescribedRun::initialize_fluid() {
  std::vector<double> rho_inside(std::size_t(g_.interior_nodes()), 0.0);
  for (std::size_t p = 0; p < parts_.size(); ++p)
    if (parts_[p].spec.kind == ParticleKind::Membrane)
      for (std::int64_t k : boundary_.enclosed(p))
        rho_inside[std::size_t(k)] = parts_[p].interior_density;
  const InitialField base = setup_.initial_field();
  const Grid g = g_;
  solver_->initialize([&](int x, int y, int z) {
    NodeState s = base(x, y, z);
    const double r = rho_inside[std::size_t(x + std::int64_t(g.nx) * (y + std::int64_t(g.ny) * z))];
    if (r > 0.0) s.rho = r;
    return s;
  });
}

void PrescribedRun::write_particles(long step) {
  for (std::size_t p = 0; p < parts_.size(); ++p)
    boundary_.nodal_forces(*solver_, p, surfaces_[p], Spreading::Linear, 0.0, nodal_[p]);
  pout_.write(step, surfaces_, nodal_);
}

void PrescribedRun::check() {
  d_ = solver_->diagnose();
  check_stability(
      d_,
      {boundary_.expected_mass(d0_.mass), d0_.mass,
       "fluid mass off its bookkeeping (initial + refilled - covered + moved by the links)"},
      setup_, *solver_, out_, ctx_.folder.log());
}

void PrescribedRun::track(const BoundaryUpdate& u) {
  unmatched_ += u.unmatched;
  links_min_ = std::min(links_min_, u.links);
  links_max_ = std::max(links_max_, u.links);
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    const auto n = std::int64_t(boundary_.enclosed(p).size());
    enclosed_min_[p] = std::min(enclosed_min_[p], n);
    enclosed_max_[p] = std::max(enclosed_max_[p], n);
  }
}

/// The fluid's load on each particle after step t (and the near-contact force at t + 1), summed
/// over the averaging window.
void PrescribedRun::take_loads(long t) {
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    last_[p] = boundary_.load(*solver_, p, moving_[p].centre(double(t)));
    if (approach_ && p == 0) approach_->record(t, last_[p].force, contact_.force(0));
    if (t >= window_start_) {
      for (int a = 0; a < 3; ++a) {
        mean_[p].force[a] += last_[p].force[a];
        mean_[p].torque[a] += last_[p].torque[a];
      }
      ++mean_[p].n;
    }
  }
}

void PrescribedRun::step(long t) {
  const auto start = std::chrono::steady_clock::now();
  if (any_moves_ && t > 0) {
    for (std::size_t p = 0; p < moving_.size(); ++p) surfaces_[p] = moving_[p].at(double(t));
    track(boundary_.update(*solver_, surfaces_));
  }
  solver_->advance(1);
  boundary_.stepped();
  step_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  contact_.evaluate(double(t + 1), t + 1);
  take_loads(t);
  const long done = t + 1;
  if (t >= window_start_ && (done - window_start_) % sample_every_ == 0) {
    const Diagnostics s = solver_->diagnose();
    for (int a = 0; a < 3; ++a) momentum_sum_[a] += s.momentum[a];
    mass_sum_ += s.mass;
    ++momentum_samples_;
  }
  ctx_.status.update(done);
  if (done % check_every_ == 0 || done == steps_) {
    check();
    for (std::size_t p = 0; p < parts_.size(); ++p)
      history_[p].push_back({done, last_[p].force[0], last_[p].force[1], last_[p].force[2],
                             last_[p].normal, boundary_.enclosed(p).size()});
  }
  if (interval_ > 0 && done % interval_ == 0) {
    out_.write(*solver_);
    write_particles(done);
  }
}

/// Particle p's block of the summary; `enclosed_dev` gets its enclosed-node deviation.
nlohmann::json PrescribedRun::particle_report(std::size_t p, const Vec& fmean,
                                              double& enclosed_dev) const {
  const auto& ref = moving_[p].reference();
  const double V = ref.volume();
  enclosed_dev =
      std::max(std::abs(double(enclosed_min_[p]) - V), std::abs(double(enclosed_max_[p]) - V)) / V;
  Vec tmean{0, 0, 0};
  for (int a = 0; a < 3; ++a) tmean[a] = mean_[p].n > 0 ? mean_[p].torque[a] / mean_[p].n : 0.0;
  return {{"kind", parts_[p].spec.kind == ParticleKind::Solid ? "solid" : "membrane"},
          {"force", last_[p].force},
          {"torque", last_[p].torque},
          {"force_mean", fmean},
          {"torque_mean", tmean},
          {"normal_force", last_[p].normal},
          {"links", last_[p].links},
          {"contact_force", contact_.force(p)},
          {"enclosed_nodes", boundary_.enclosed(p).size()},
          {"enclosed_nodes_range", {enclosed_min_[p], enclosed_max_[p]}},
          {"enclosed_vs_mesh_volume", enclosed_dev},
          {"mesh_volume", ref.volume()},
          {"mesh_area", ref.area()},
          {"mesh_edge", ref.mean_edge_length()},
          {"centre", moving_[p].centre(double(solver_->time()))},
          {"history_columns", {"step", "fx", "fy", "fz", "normal", "enclosed_nodes"}},
          {"history", history_[p]}};
}

/// The case's analytic check of a finished run (the periodic array's drag, a membrane's pressure).
void PrescribedRun::report_analytic(nlohmann::json& m, const std::vector<Vec>& fmean, const Vec& U,
                                    double fluid_mass) const {
  if (setup_.analytic == "periodic_sphere_drag")
    report_periodic_drag(setup_,
                         {fmean[0], U, moving_[0].velocity(), fluid_mass, parts_[0].radius,
                          std::int64_t(boundary_.enclosed(0).size())},
                         m);
  if (setup_.analytic == "membrane_pressure") {
    // A fixed membrane holding a denser interior at rest: the outward force is Delta p x area.
    const double dp = (parts_[0].interior_density - 1.0) * d3q19::cs2;
    const double area = moving_[0].reference().area();
    m["analytic"] = "membrane_pressure";
    m["reference"] = dp * area;
    m["reference_meaning"] =
        "c_s^2 (interior_density - 1) x mesh area; relative_error = |outward link force - "
        "reference| / reference";
    m["relative_error"] = std::abs(last_[0].normal - dp * area) / std::abs(dp * area);
    m["net_force_over_normal"] =
        std::sqrt(last_[0].force[0] * last_[0].force[0] + last_[0].force[1] * last_[0].force[1] +
                  last_[0].force[2] * last_[0].force[2]) /
        std::abs(last_[0].normal);
  }
}

coupling::RunResult PrescribedRun::finish(const std::string& status) {
  if (interval_ == 0 || solver_->time() % interval_ != 0) {
    out_.write(*solver_);
    write_particles(solver_->time());
  }
  coupling::RunResult r;
  r.steps = solver_->time();
  r.status = status;
  auto& m = r.metrics;
  m["mlups"] = step_seconds_ > 0 ? volume_ * double(r.steps) / step_seconds_ / 1e6 : 0.0;
  m["threads"] = omp_get_max_threads();
  m["mass"] = d_.mass;
  m["mass_added"] = boundary_.mass_added();
  m["mass_removed"] = boundary_.mass_removed();
  m["mass_by_links"] = boundary_.mass_by_links();
  m["mass_bookkeeping_error"] = (d_.mass - boundary_.expected_mass(d0_.mass)) / d0_.mass;
  m["unmatched_links"] = unmatched_;
  m["links_range"] = {links_min_, links_max_};
  m["max_mach"] = d_.max_mach;
  m["nu"] = setup_.nu();
  m["force_average_window"] = {window_start_, r.steps};
  m["force_convention"] =
      "force BY the fluid ON the particle, sum of link momentum exchanges (2.13), lattice units";
  Vec U{0, 0, 0};
  for (int a = 0; a < 3; ++a)
    U[a] = momentum_samples_ > 0 ? momentum_sum_[a] / momentum_samples_ / volume_ : 0.0;
  const double fluid_mass = momentum_samples_ > 0 ? mass_sum_ / momentum_samples_ : d_.mass;
  m["superficial_momentum"] = U;
  nlohmann::json plist = nlohmann::json::array();
  std::vector<Vec> fmean(parts_.size());
  double enclosed_worst = 0.0;
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    for (int a = 0; a < 3; ++a) fmean[p][a] = mean_[p].n > 0 ? mean_[p].force[a] / mean_[p].n : 0.0;
    double dev = 0.0;
    plist.push_back(particle_report(p, fmean[p], dev));
    enclosed_worst = std::max(enclosed_worst, dev);
  }
  m["particles"] = plist;
  m["near_contact"] = contact_.report();
  if (approach_) approach_->finish(m, ctx_.folder.dir());
  m["enclosed_vs_mesh_volume"] = enclosed_worst;
  m["enclosed_vs_mesh_volume_meaning"] =
      "max over particles and steps of |enclosed nodes - mesh volume| / mesh volume (one lattice "
      "node "
      "per unit volume)";
  if (status == "ok") report_analytic(m, fmean, U, fluid_mass);
  ctx_.folder.log().info("done: " + m.dump().substr(0, 2000));
  return r;
}

}  // namespace

coupling::RunResult run_fluid_particles(coupling::RunContext& ctx) {
  PrescribedRun run(ctx);
  for (long t = 0; t < run.steps(); ++t) {
    if (ctx.interrupted) return run.finish("interrupted");
    run.step(t);
  }
  return run.finish("ok");
}

}  // namespace lbfea::fluid
