#include "fluid_lbm/setup/fluid_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "coupling_protocol/endpoint/participant.hpp"
#include "fluid_lbm/analytic/compare.hpp"
#include "fluid_lbm/boundary/lees_edwards.hpp"
#include "fluid_lbm/coupled/participant.hpp"
#include "fluid_lbm/io/field_output.hpp"
#include "fluid_lbm/setup/fluid_case.hpp"
#include "fluid_lbm/setup/particle_run.hpp"
#include "fluid_lbm/setup/stability_check.hpp"

namespace lbfea::fluid {
namespace {}  // namespace

coupling::RunResult run_fluid(coupling::RunContext& ctx) {
  if (coupling::protocol::is_coupled_case(ctx.c)) return run_fluid_coupled(ctx);
  if (!ctx.c.tables("fluid.particle").empty()) return run_fluid_particles(ctx);
  const FluidSetup setup = read_fluid_case(ctx.c);
  if (setup.threads > 0) omp_set_num_threads(setup.threads);
  auto solver = FluidSolver::create(setup.params, setup.precision);
  solver->initialize(setup.initial_field());
  FieldOutput out(ctx.folder.dir());
  const long interval = ctx.c.has("output") ? ctx.c.table("output").integer("interval") : 0;
  const long steps = ctx.steps, check_every = setup.check_interval;
  const Grid& g = setup.params.grid;
  ctx.folder.log().info("fluid " + std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" +
                        std::to_string(g.nz) + ", " + std::to_string(solver->threads()) +
                        (solver->threads() == 1 ? " thread, " : " threads, ") +
                        std::to_string(solver->bytes() >> 20) + " MiB of populations");

  const Diagnostics d0 = solver->diagnose();
  check_stability(d0, {d0.mass, d0.mass}, setup, *solver, out, ctx.folder.log());
  if (interval > 0) out.write(*solver);

  // Taylor-Green: the viscosity is measured from the energy decay between t1 and the end, t1 a
  // quarter of the run in, after the initial acoustic transient.
  const bool tg = setup.analytic == "taylor_green";
  const long t1 = steps / 4;
  double e1 = tg ? analytic::kinetic_energy(*solver) : 0.0;
  long t1_used = 0;

  double step_seconds = 0.0;
  Diagnostics d = d0;
  std::string status = "ok";
  while (solver->time() < steps) {
    if (ctx.interrupted) {
      status = "interrupted";
      break;
    }
    const long t = solver->time();
    long next = std::min(steps, (t / check_every + 1) * check_every);
    if (interval > 0) next = std::min(next, (t / interval + 1) * interval);
    if (tg && t < t1) next = std::min(next, t1);
    const auto start = std::chrono::steady_clock::now();
    solver->advance(next - t);
    step_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ctx.status.update(next);
    if (next % check_every == 0 || next == steps) {
      d = solver->diagnose();
      check_stability(d, {d0.mass, d0.mass}, setup, *solver, out, ctx.folder.log());
    }
    if (interval > 0 && next % interval == 0) out.write(*solver);
    if (tg && next == t1 && t1 > 0) {
      e1 = analytic::kinetic_energy(*solver);
      t1_used = t1;
    }
  }
  if (interval == 0 || solver->time() % interval != 0) out.write(*solver);

  coupling::RunResult r;
  r.steps = solver->time();
  r.status = status;
  auto& m = r.metrics;
  const double updates = double(g.interior_nodes()) * double(r.steps);
  m["mlups"] = step_seconds > 0 ? updates / step_seconds / 1e6 : 0.0;
  m["threads"] = solver->threads();
  m["precision"] = setup.precision == Precision::Float ? "float" : "double";
  m["mass"] = d.mass;
  m["mass_relative_change"] = (d.mass - d0.mass) / d0.mass;
  m["momentum"] = d.momentum;
  m["max_mach"] = d.max_mach;
  m["nu"] = setup.nu();
  if (setup.params.faces.lees_edwards()) {
    const double U = setup.params.faces.lees_edwards_velocity;
    m["lees_edwards"] = {
        {"shear_rate", U / g.ny},
        {"velocity_jump", U},
        {"offset",
         lees_edwards_offset(setup.params.faces.lees_edwards_offset_velocity(), r.steps, g.nx)},
        {"offset_held", setup.params.faces.lees_edwards_offset_held},
        {"interpolation",
         setup.params.faces.lees_edwards_interpolation == LeesEdwardsInterpolation::Cubic
             ? "cubic"
             : "linear"}};
  }
  if (status == "ok") {
    const std::string& an = setup.analytic;
    if (an == "poiseuille" || an == "couette" || an == "uniform_shear" || an == "shear_startup") {
      const auto c = an == "poiseuille"      ? analytic::compare_poiseuille(*solver)
                     : an == "couette"       ? analytic::compare_couette(*solver)
                     : an == "uniform_shear" ? analytic::compare_uniform_shear(*solver)
                                             : analytic::compare_shear_startup(*solver);
      m["analytic"] = setup.analytic;
      m["reference"] = c.reference;
      m["reference_meaning"] =
          "RMS of the analytic velocity u_x; relative_error = RMS(u_x - exact)/reference";
      m["relative_error"] = c.relative_error;
      m["max_transverse_velocity"] = c.max_transverse_velocity;
    } else if (tg) {
      const analytic::TaylorGreen sol{setup.tg_u0, double(g.nx), double(g.ny), setup.nu()};
      const double e2 = analytic::kinetic_energy(*solver);
      const double nu = sol.viscosity_from_energy(e1, double(t1_used), e2, double(r.steps));
      m["analytic"] = "taylor_green";
      m["reference"] = setup.nu();
      m["reference_meaning"] = "nu = (tau - 1/2)/3; relative_error = |nu_measured - nu| / nu";
      m["nu_measured"] = nu;
      m["relative_error"] = std::abs(nu - setup.nu()) / setup.nu();
      m["velocity_relative_error"] = analytic::taylor_green_field_error(*solver, sol);
      m["decay_window"] = {t1_used, r.steps};
    }
  }
  ctx.folder.log().info("done: " + m.dump());
  return r;
}

}  // namespace lbfea::fluid
