#include "fluid_lbm/coupled/participant.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/endpoint/endpoint.hpp"
#include "coupling_protocol/endpoint/participant.hpp"
#include "coupling_protocol/units/lattice_units.hpp"
#include "fluid_lbm/coupled/contact_guard.hpp"
#include "fluid_lbm/coupled/link_traffic.hpp"
#include "fluid_lbm/coupled/membrane_interiors.hpp"
#include "fluid_lbm/coupled/surfaces.hpp"
#include "fluid_lbm/coupled/wall_stress.hpp"
#include "fluid_lbm/io/field_output.hpp"
#include "fluid_lbm/setup/fluid_case.hpp"
#include "fluid_lbm/setup/stability_check.hpp"

namespace lbfea::fluid {

namespace fs = std::filesystem;
namespace proto = coupling::protocol;
namespace ckpt = coupling::checkpoint;

namespace {

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

/// Link counts over the run.
struct LinkStats {
  std::int64_t min = -1, max = 0, unmatched = 0, switched = 0;
  void note(const BoundaryUpdate& u) {
    min = min < 0 ? u.links : std::min(min, u.links);
    max = std::max(max, u.links);
    unmatched += u.unmatched;
    switched += u.switched;
  }
};

class FluidParticipant {
 public:
  explicit FluidParticipant(coupling::RunContext& ctx);
  coupling::RunResult run();

 private:
  void handshake();
  /// Receives the surfaces of this step (rolling back a repeated step) and updates the links.
  /// Returns the message's control bits.
  std::uint32_t take_surfaces();
  void initialise(const BoundaryUpdate& u);
  void lattice_steps();
  void publish_tractions();
  void check();
  /// The state the next coupling step starts from (before its links are found), and back.
  void save_checkpoint();
  void restore_checkpoint();
  /// Logs what the run will write (fields, checkpoints); InputError when the disk cannot hold it.
  void check_disk() const;
  coupling::RunResult report();

  coupling::RunContext& ctx_;
  const FluidSetup setup_;
  const proto::CouplingConfig cfg_;
  std::unique_ptr<FluidSolver> solver_;
  std::unique_ptr<proto::FluidEndpoint> ep_;
  FieldOutput out_;
  const long interval_;
  ckpt::CheckpointSet checkpoints_;
  std::optional<ckpt::Saved> restart_;  ///< --restart: read at start, restored at the handshake

  const proto::Scene* scene_ = nullptr;
  std::optional<Surfaces> surfaces_;
  std::optional<ParticleBoundary> boundary_;
  std::optional<ParticleBoundary> saved_boundary_;  ///< iterated scheme: the step's start
  std::vector<std::byte> snapshot_;
  LinkTraffic traffic_;
  LinkStats links_;
  WallStress wall_stress_;
  Diagnostics d0_, d_;

  std::int64_t step_ = 0, k_ = 1;
  bool initialised_ = false;
  bool near_contact_ = false;  ///< [contact] enabled: surfaces may come within a link
  std::string status_ = "ok";
  double wait_s_ = 0.0, step_s_ = 0.0, link_s_ = 0.0;
  double first_link_s_ = 0.0;  ///< the first update of this process (all link lists built anew)
  bool first_update_done_ = false;
  /// The link work by stage, this process's updates after its first (not checkpointed: timing),
  /// summed here from each update's own figures: an iterated step rolls the boundary back.
  UpdateSeconds stages_;
  double forces_s_ = 0.0, publish_s_ = 0.0;
  std::int64_t repeats_ = 0, coupling_steps_ = 0;
};

FluidParticipant::FluidParticipant(coupling::RunContext& ctx)
    : ctx_(ctx),
      setup_(read_fluid_case(ctx.c)),
      cfg_(proto::read_coupling(ctx.c)),
      out_(ctx.folder.dir()),
      interval_(long(ctx.c.table("output").integer("interval"))),
      checkpoints_(ctx.folder.dir(), proto::Role::Fluid, ckpt::case_hash(ctx.c)),
      wall_stress_(setup_.params) {
  if (ctx.options.restart) {
    restart_.emplace(ckpt::open(*ctx.options.restart, proto::Role::Fluid, ckpt::case_hash(ctx.c)));
    step_ = restart_->step();
  }
  if (setup_.threads > 0) omp_set_num_threads(setup_.threads);
  solver_ = FluidSolver::create(setup_.params, setup_.precision);
  ep_ = proto::make_fluid_endpoint(ctx, cfg_);
}

void FluidParticipant::check_disk() const {
  const double nodes = double(setup_.params.grid.interior_nodes());
  const long left = long(ctx_.steps - step_);
  const double outputs = interval_ > 0 ? double(left / interval_ + 2) : 1.0;
  double reused = 0.0;  // a restart in place overwrites its checkpoints
  for (const auto& f : ckpt::files_in(ctx_.folder.dir())) reused += double(fs::file_size(f));
  // Per node: density and velocity (32 B) per output. Per checkpoint (two of them): the
  // populations, interior tau (8 B per stored node) and the solid mask (1 B per node); the
  // particles' insides (at most 8 B per node) are left out.
  const double storage = double(setup_.params.grid.storage_nodes());
  coupling::check_disk(ctx_.folder.dir(),
                       {{"fields", outputs * (32.0 * nodes + 8192.0)},
                        {"checkpoints", 2.0 * (double(solver_->bytes()) + 8.0 * storage + nodes)}},
                       reused, ctx_.folder.log());
}

coupling::RunResult FluidParticipant::run() {
  proto::run_exchange(
      *ep_, proto::Role::Fluid,
      [&] {
        handshake();
        for (;;) {
          const std::uint32_t control = take_surfaces();
          if (control & proto::kStop) {
            if (step_ < ctx_.steps) status_ = "interrupted";
            break;
          }
          lattice_steps();
          wall_stress_.record(solver_->time(), *solver_);
          publish_tractions();
          step_ += k_;
          if (interval_ > 0 && step_ % interval_ == 0) out_.write(*solver_);
        }
        check();
        wall_stress_.write_csv(ctx_.folder.dir() / "wall_stress.csv");
        if (interval_ == 0 || solver_->time() % interval_ != 0) out_.write(*solver_);
      },
      [&](const coupling::NumericalInstability& e) {
        // A fluid check names a node; in a scene of particles, say which particle is nearest to it.
        return surfaces_
                   ? with_nearest_particle(e.where(), surfaces_->states(), whole_box(setup_.params))
                   : e.where();
      },
      [](bool) {});
  return report();
}

void FluidParticipant::handshake() {
  const auto t0 = clock_type::now();
  scene_ = &ep_->handshake(proto::scene_settings(cfg_), step_);
  wait_s_ += since(t0);
  k_ = scene_->substeps;
  const auto& ft = ctx_.c.table("fluid");
  // 0 = the exterior tau; interior_viscosity (e.g. "6 cP") gives tau_in = 1/2 + 3 mu_in / rho_in.
  surfaces_.emplace(*scene_, coupling::units::interior_relaxation_time(
                                 ft.real("interior_tau"), ft.real("interior_viscosity"), 0.0,
                                 ft.real("interior_density")));
  boundary_.emplace(setup_.params, surfaces_->specs());
  near_contact_ = coupling::contact::read_contact(ctx_.c).enabled;
  boundary_->allow_close_surfaces(near_contact_);
  check_disk();
  if (restart_) restore_checkpoint();
  saved_boundary_ = boundary_;
}

void FluidParticipant::save_checkpoint() {
  ckpt::State s;
  std::vector<std::byte> populations;
  solver_->save(populations);
  s.bytes("fluid.solver", std::move(populations));
  boundary_->save(s);
  s.value("fluid.initial_diagnostics", d0_);
  s.value("fluid.link_stats", links_);
  s.value("fluid.figures", std::array<double, 5>{wait_s_, step_s_, link_s_, double(repeats_),
                                                 double(coupling_steps_)});
  s.strings("fluid.output.series", out_.grids());
  s.array("fluid.wall_stress", wall_stress_.rows());
  const ckpt::Written w = checkpoints_.write(step_, s);
  ctx_.folder.log().info("checkpoint at step " + std::to_string(step_) + " -> " + w.file.string() +
                         " (" + std::to_string(w.bytes >> 20) + " MiB, " +
                         std::to_string(w.seconds) + " s)");
}

void FluidParticipant::restore_checkpoint() {
  const ckpt::Saved& in = *restart_;
  const auto populations = in.bytes("fluid.solver");
  solver_->restore(std::vector<std::byte>(populations.begin(), populations.end()));
  if (solver_->time() != step_)
    throw coupling::InputError(in.file().string() + ": the fluid state is at step " +
                               std::to_string(solver_->time()) + ", the checkpoint's header says " +
                               std::to_string(step_) + "; rerun from step 0");
  boundary_->restore(in);
  d0_ = in.value<Diagnostics>("fluid.initial_diagnostics");
  wall_stress_.set_rows(in.array<WallStress::Row>("fluid.wall_stress"));
  links_ = in.value<LinkStats>("fluid.link_stats");
  const auto f = in.value<std::array<double, 5>>("fluid.figures");
  wait_s_ = f[0];
  step_s_ = f[1];
  link_s_ = f[2];
  repeats_ = std::int64_t(f[3]);
  coupling_steps_ = std::int64_t(f[4]);
  out_.resume(in.strings("fluid.output.series"));
  initialised_ = true;
  ctx_.status.resume(step_);
  ctx_.folder.log().info("restarted from " + in.file().string() + " at step " +
                         std::to_string(step_));
  restart_.reset();
}

std::uint32_t FluidParticipant::take_surfaces() {
  auto t0 = clock_type::now();
  const proto::SurfaceView sv = ep_->receive_surface(step_);
  wait_s_ += since(t0);
  const bool repeat = (sv.control & proto::kIterate) != 0;
  // The checkpoint holds the state before this step's links: a restart finds them again.
  if ((sv.control & proto::kCheckpoint) && !repeat && initialised_) save_checkpoint();
  if (repeat) {  // iterated scheme: step sv.step again from its start, with a new interface guess
    step_ = sv.step;
    solver_->restore(snapshot_);
    boundary_ = saved_boundary_;
    ++repeats_;
  }
  surfaces_->set(sv);
  try {
    check_wall_clearance(whole_box(setup_.params), surfaces_->states(), step_,
                         near_contact_ ? 0.0 : 1.0);
  } catch (const coupling::NumericalInstability&) {
    if (step_ > 0) out_.write(*solver_, "unstable");  // the state is finite: keep it for inspection
    throw;
  }
  t0 = clock_type::now();
  const UpdateSeconds before = boundary_->update_seconds();
  const BoundaryUpdate u = boundary_->update(*solver_, surfaces_->states());
  const double took = since(t0);
  link_s_ += took;
  if (!first_update_done_) first_link_s_ = took;
  if (first_update_done_) stages_ += boundary_->update_seconds() - before;
  first_update_done_ = true;
  links_.note(u);
  if (!initialised_) initialise(u);
  if (cfg_.iterated && !repeat) {
    solver_->save(snapshot_);
    saved_boundary_ = boundary_;
    ++coupling_steps_;
  }
  return sv.control;
}

/// The initial state: the case's field, membrane interiors at fluid.interior_density.
void FluidParticipant::initialise(const BoundaryUpdate& u) {
  initialised_ = true;
  const double rho_in = ctx_.c.table("fluid").real("interior_density");
  solver_->initialize(initial_field_with_interiors(setup_, *boundary_, surfaces_->specs(), rho_in));
  d0_ = solver_->diagnose();
  check();
  if (interval_ > 0) out_.write(*solver_);
  const Grid& g = setup_.params.grid;
  ctx_.folder.log().info("coupled fluid " + std::to_string(g.nx) + "x" + std::to_string(g.ny) +
                         "x" + std::to_string(g.nz) + ", " + std::to_string(surfaces_->size()) +
                         " particle(s), " + std::to_string(u.links) +
                         " links, k = " + std::to_string(k_) + ", " +
                         std::to_string(solver_->threads()) + " threads");
}

/// The k lattice steps of one coupling step, accumulating the link forces, with the fluid checks.
void FluidParticipant::lattice_steps() {
  const auto t0 = clock_type::now();
  traffic_.start(*boundary_);
  link_s_ += since(t0);
  forces_s_ += since(t0);
  for (std::int64_t sub = 0; sub < k_; ++sub) {
    const auto t0 = clock_type::now();
    solver_->advance(1);
    boundary_->stepped();
    step_s_ += since(t0);
    const auto t1 = clock_type::now();
    traffic_.accumulate(*boundary_, *solver_, long(k_));
    link_s_ += since(t1);
    forces_s_ += since(t1);
    const long done = solver_->time();
    if (done % setup_.check_interval == 0) check();
    ctx_.status.update(done);
  }
}

void FluidParticipant::publish_tractions() {
  const auto t0 = clock_type::now();
  proto::TractionSlot& slot = ep_->traction_slot(step_);
  wait_s_ += since(t0);
  const auto t1 = clock_type::now();
  traffic_.publish(*boundary_, *scene_, surfaces_->states(), slot);
  link_s_ += since(t1);
  publish_s_ += since(t1);
  ep_->publish_tractions(std::uint32_t(k_));
}

void FluidParticipant::check() {
  d_ = solver_->diagnose();
  // Surfaces across Lees-Edwards faces: the faces' interpolation drifts the mass a little; it is
  // put back here and reported (ParticleBoundary::correct_shear_face_mass).
  d_.mass += boundary_->correct_shear_face_mass(*solver_, d_.mass, d0_.mass);
  check_stability(d_,
                  {boundary_->expected_mass(d0_.mass), d0_.mass,
                   "fluid mass off its bookkeeping (initial + refilled - covered + moved by the "
                   "links)"},
                  setup_, *solver_, out_, ctx_.folder.log());
}

coupling::RunResult FluidParticipant::report() {
  coupling::RunResult r;
  r.status = status_;
  r.steps = solver_->time();
  auto& m = r.metrics;
  const double volume = double(setup_.params.grid.interior_nodes());
  m["mean_velocity"] = {d_.momentum[0] / d_.mass, d_.momentum[1] / d_.mass,
                        d_.momentum[2] / d_.mass};
  m["mean_velocity_meaning"] =
      "fluid momentum / fluid mass (the net flux a settling case should keep near 0)";
  m["mass_added"] = boundary_->mass_added();
  m["mass_removed"] = boundary_->mass_removed();
  m["mass_by_links"] = boundary_->mass_by_links();
  if (setup_.params.faces.lees_edwards())
    m["mass_corrected_at_lees_edwards_faces"] = boundary_->mass_corrected() / d0_.mass;
  m["mass_bookkeeping_error"] = (d_.mass - boundary_->expected_mass(d0_.mass)) / d0_.mass;
  m["membrane_nodes_switched"] = links_.switched;
  m["mlups"] = step_s_ > 0 ? volume * double(r.steps) / step_s_ / 1e6 : 0.0;
  m["threads"] = solver_->threads();
  m["nu"] = setup_.nu();
  m["max_mach"] = d_.max_mach;
  m["mass"] = d_.mass;
  m["links_range"] = {links_.min, links_.max};
  if (wall_stress_.active()) m["wall_stress"] = wall_stress_.report(r.steps - r.steps / 5);
  m["unmatched_links"] = links_.unmatched;
  m["seconds_lattice"] = step_s_;
  m["seconds_links"] = link_s_;
  m["seconds_links_first_update"] = first_link_s_;
  m["seconds_links_by_stage"] = {
      {"enclose_and_flags", stages_.enclose}, {"refill", stages_.refill},
      {"find_cut_links", stages_.find},       {"settle_shared_links", stages_.settle},
      {"install", stages_.install},           {"link_forces", forces_s_},
      {"spread_and_publish", publish_s_}};
  m["seconds_links_by_stage_meaning"] =
      "this process's link work after its first update, by stage (the updates' stages, the link "
      "forces accumulated each lattice step, their spreading and writing to the exchange); not "
      "carried across a restart";
  m["seconds_waiting_for_solid"] = wait_s_;
  m.update(proto::scheme_metrics(
      cfg_, coupling_steps_ > 0 ? 1.0 + double(repeats_) / double(coupling_steps_) : 1.0));
  if (cfg_.iterated) m["repeated_fluid_steps"] = repeats_;
  m["membrane_pressure_jump"] =
      membrane_pressure_jumps(*solver_, *boundary_, surfaces_->specs(), d_);
  m["membrane_pressure_jump_meaning"] =
      "c_s^2 (mean interior density - mean exterior fluid density), per particle (0 for solid "
      "ones)";
  return r;
}

}  // namespace

coupling::RunResult run_fluid_coupled(coupling::RunContext& ctx) {
  FluidParticipant fluid(ctx);
  return fluid.run();
}

}  // namespace lbfea::fluid
