#include "solid_fea/coupled/participant.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include <Eigen/Geometry>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/endpoint/endpoint.hpp"
#include "coupling_protocol/endpoint/participant.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "coupling_protocol/interface/interface_iteration.hpp"
#include "solid_fea/coupled/bulk_stress.hpp"
#include "solid_fea/coupled/contact_loads.hpp"
#include "solid_fea/coupled/growth_guard.hpp"
#include "solid_fea/coupled/loads.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"
#include "solid_fea/coupled/scene.hpp"
#include "solid_fea/coupled/shear_wrap.hpp"
#include "solid_fea/coupled/stability_advice.hpp"
#include "solid_fea/coupled/state_guards.hpp"
#include "solid_fea/coupled/verification.hpp"
#include "solid_fea/io/surface_writer.hpp"

namespace lbfea::solid {

namespace proto = coupling::protocol;
namespace ckpt = coupling::checkpoint;
using nlohmann::json;

namespace {

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

/// When the summary's averages start and how often a diagnostics row is taken.
struct Cadence {
  long diagnostics = 10, output = 0, average_from = 0;
};

Cadence read_cadence(const coupling::RunContext& ctx, long k) {
  const auto& s = ctx.c.table("solid");
  Cadence c;
  c.diagnostics =
      s.integer("diagnostics_interval") > 0 ? long(s.integer("diagnostics_interval")) : 10 * k;
  c.output = long(ctx.c.table("output").integer("interval"));
  const long average =
      s.integer("average_steps") > 0 ? long(s.integer("average_steps")) : ctx.steps / 5;
  c.average_from = std::max(0L, ctx.steps - average);
  return c;
}

/// Every particle's surface velocities as one interface vector (3 per node, scene order).
std::vector<double> interface_velocities(const CoupledScene& scene, const ParticleSystem& sys) {
  std::vector<double> v(3 * std::size_t(scene.table.n_nodes()));
  for (long p = 0; p < sys.size(); ++p) {
    const Eigen::Matrix3Xd vp = sys.velocities(p);
    std::copy(vp.data(), vp.data() + vp.size(),
              v.begin() + std::ptrdiff_t(3 * scene.table.particles[std::size_t(p)].node_offset));
  }
  return v;
}

/// The status line's metric of a particle's latest row: its Taylor deformation and mean radius
/// (what the capsule and inflation studies follow) and its speed (settling, collisions).
std::string key_metric(const ParticleRow& r) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "particle %ld: D %.4f  R %.4f  |v| %.3g", r.particle, r.D,
                r.mean_radius, r.velocity.norm());
  return buf;
}

class SolidParticipant {
 public:
  explicit SolidParticipant(coupling::RunContext& ctx);
  coupling::RunResult run();

 private:
  void advise();
  void publish_surface(std::uint32_t control, const std::vector<double>* guess);
  void receive_loads();
  void iterate();
  void observe();
  void advance();
  void keep_last_good(bool unstable);
  /// The control bits of this step: the protocol's, the checkpoint cadence's.
  std::uint32_t control();
  /// The state this coupling step starts from, and back (--restart).
  ckpt::State state() const;
  void save_checkpoint();
  void restore_checkpoint(const ckpt::Saved& in);
  /// Logs what the run will write (surfaces, particles.csv, checkpoints); InputError when the
  /// disk cannot hold it.
  void check_disk() const;
  coupling::RunResult report();

  coupling::RunContext& ctx_;
  const proto::CouplingConfig cfg_;
  const proto::FlowScales flow_;
  const long k_;
  const Cadence cadence_;
  const GuardSettings guards_;
  const GrowthSettings growth_;
  CoupledScene scene_;
  Loads loads_;
  ContactLoads contact_;
  ShearWrap wrap_;
  ParticleDiagnostics diagnostics_;
  proto::InterfaceIteration iteration_;
  std::unique_ptr<proto::SolidEndpoint> ep_;
  SurfaceWriter writer_;
  ckpt::CheckpointSet checkpoints_;
  ckpt::Cadence cadence_ckpt_;
  json type_info_ = json::object();

  long step_ = 0, start_step_ = 0;
  std::vector<Eigen::Matrix3Xd> xs_;  ///< the surfaces of this step's start, as the fluid sees them
  ParticleSystem trial_;              ///< iterated scheme: the step's end for the current guess
  ParticleSystem last_good_;          ///< the state of the last completed step
  long last_good_step_ = 0;
  std::string status_ = "ok";
  double wait_s_ = 0, solve_s_ = 0;
  long exchanges_ = 0, unconverged_ = 0;
};

SolidParticipant::SolidParticipant(coupling::RunContext& ctx)
    : ctx_(ctx),
      cfg_(proto::read_coupling(ctx.c)),
      flow_(proto::flow_scales(ctx.c)),
      k_(long(cfg_.substeps)),
      cadence_(read_cadence(ctx, k_)),
      guards_{ctx.c.table("solid").real("volume_tolerance"),
              ctx.c.table("solid").real("max_deformation"),
              ctx.c.table("solid").real("max_strain")},
      growth_(read_growth_settings(ctx.c.table("solid"), cadence_.diagnostics)),
      scene_(build_scene(ctx.c, cfg_, flow_, ctx.folder.log(), flow_.whole_box())),
      loads_(scene_, read_load_settings(ctx.c.table("solid"))),
      contact_(ctx.c, scene_, flow_, read_load_settings(ctx.c.table("solid"))),
      wrap_(flow_),
      diagnostics_(scene_, {flow_.viscosity, flow_.interior_viscosity}),
      iteration_({cfg_.tolerance, cfg_.max_iterations, cfg_.relaxation}),
      writer_(ctx.folder.dir()),
      checkpoints_(ctx.folder.dir(), proto::Role::Solid, ckpt::case_hash(ctx.c)),
      cadence_ckpt_(ctx.c.table("run").integer("checkpoint_steps"),
                    ctx.c.table("run").real("checkpoint_minutes")) {
  advise();
  if (growth_.window > 0)
    ctx.folder.log().info(
        "slow-growth check: stops a particle whose deformation-energy oscillation "
        "grows x" +
        std::to_string(growth_.factor) + " per " + std::to_string(growth_.window) + " steps, " +
        std::to_string(growth_.windows) + " windows in a row");
  if (flow_.shear_rate != 0.0)
    ctx.status.set_clock("gammadot t", std::abs(flow_.shear_rate));
  else if (ctx.c.table("units").given("dt_s"))
    ctx.status.set_clock("t [s]", ctx.c.table("units").real("dt_s"));
  if (ctx.options.restart)
    restore_checkpoint(
        ckpt::open(*ctx.options.restart, proto::Role::Solid, ckpt::case_hash(ctx.c)));
  check_disk();
  ep_ = proto::make_solid_endpoint(ctx_, cfg_);
  last_good_ = scene_.system;
  last_good_step_ = step_;
}

std::uint32_t SolidParticipant::control() {
  std::uint32_t c = proto::step_control(step_, ctx_.steps, cfg_, ep_->take_request());
  if (cadence_ckpt_.due(step_)) c |= proto::kCheckpoint;
  if (step_ == start_step_) c &= ~proto::kCheckpoint;  // nothing new since the start
  return c;
}

void SolidParticipant::save_checkpoint() {
  const ckpt::Written w = checkpoints_.write(step_, state());
  cadence_ckpt_.written();
  ctx_.folder.log().info("checkpoint at step " + std::to_string(step_) + " -> " + w.file.string() +
                         " (" + std::to_string(w.bytes >> 10) + " KiB, " +
                         std::to_string(w.seconds) + " s)");
}

void SolidParticipant::check_disk() const {
  const double nodes = double(scene_.table.n_nodes());
  double triangles = 0.0;
  for (const auto& p : scene_.table.particles) triangles += double(p.n_triangles);
  const long left = ctx_.steps - step_;
  const double outputs = cadence_.output > 0 ? double(left / cadence_.output + 2) : 1.0;
  double reused = 0.0;  // a restart in place overwrites its checkpoints
  for (const auto& f : ckpt::files_in(ctx_.folder.dir()))
    reused += double(std::filesystem::file_size(f));
  // A surface file: positions, velocities, forces (72 B) and an owner (4 B) per node, 12 B per
  // triangle; a particles.csv row about 400 characters; a checkpoint the state now and, by the
  // end, every diagnostics row (30 doubles).
  const double rows = double(scene_.size()) * double(ctx_.steps / cadence_.diagnostics + 1);
  coupling::check_disk(
      ctx_.folder.dir(),
      {{"surfaces", outputs * (76.0 * nodes + 12.0 * triangles + 8192.0)},
       {"particles.csv", 400.0 * rows},
       {"checkpoints",
        2.0 * (double(ckpt::CheckpointSet::file_bytes(state().size())) + 240.0 * rows)}},
      reused, ctx_.folder.log());
}

ckpt::State SolidParticipant::state() const {
  ckpt::State s;
  scene_.system.save(s, "solid.system.");
  diagnostics_.save(s);
  contact_.save(s);
  loads_.save(s);
  s.value("solid.figures", std::array<double, 5>{wait_s_, solve_s_, double(exchanges_),
                                                 double(unconverged_), double(wrap_.crossings())});
  s.strings("solid.output.series", writer_.grids());
  return s;
}

void SolidParticipant::restore_checkpoint(const ckpt::Saved& in) {
  scene_.system.restore(in, "solid.system.");
  diagnostics_.restore(in);
  contact_.restore(in);
  loads_.restore(in);
  const auto f = in.value<std::array<double, 5>>("solid.figures");
  wait_s_ = f[0];
  solve_s_ = f[1];
  exchanges_ = long(f[2]);
  unconverged_ = long(f[3]);
  wrap_.resume(long(f[4]));
  writer_.resume(in.strings("solid.output.series"));
  step_ = start_step_ = long(in.step());
  ctx_.status.resume(step_);
  ctx_.folder.log().info("restarted from " + in.file().string() + " at step " +
                         std::to_string(step_));
}

void SolidParticipant::advise() {
  const auto& s = ctx_.c.table("solid");
  const CouplingStep step{k_, s.real("newmark_beta"), s.real("newmark_gamma")};
  for (const TypeDescription& d : scene_.types)
    type_info_[d.name] = advise_type(d, step, ctx_.folder.log());
}

coupling::RunResult SolidParticipant::run() {
  proto::run_exchange(
      *ep_, proto::Role::Solid,
      [&] {
        auto t0 = clock_type::now();
        ep_->handshake(scene_.table, step_);
        wait_s_ += since(t0);
        for (;;) {
          const std::uint32_t control = this->control();
          xs_ = scene_.positions();
          publish_surface(control, nullptr);
          if (control & proto::kCheckpoint) save_checkpoint();
          if (control & proto::kStop) {
            if (step_ < ctx_.steps) status_ = "interrupted";
            break;
          }
          receive_loads();
          if (cfg_.iterated) iterate();
          observe();
          advance();
          ctx_.status.update(step_);
        }
      },
      [](const coupling::NumericalInstability& e) { return e.where(); },
      [&](bool unstable) { keep_last_good(unstable); });
  // The loop stops before observing its last step, so that state is not written yet, whatever the
  // output interval (the fluid writes its fields there too: the two series end together).
  writer_.write(scene_.system, step_, loads_.forces());
  diagnostics_.write_csv(ctx_.folder.dir() / "particles.csv");
  return report();
}

/// The surface of this step as the fluid sees it: positions xs_ (the step's start), velocities of
/// the state or, iterating, the interface guess (3 per node, all particles).
void SolidParticipant::publish_surface(std::uint32_t control, const std::vector<double>* guess) {
  const ParticleSystem& sys = scene_.system;
  auto t0 = clock_type::now();
  proto::SurfaceSlot slot = ep_->surface_slot(step_);
  wait_s_ += since(t0);
  for (long p = 0; p < sys.size(); ++p) {
    const auto& e = scene_.table.particles[std::size_t(p)];
    const Eigen::Matrix3Xd& x = xs_[std::size_t(p)];
    std::copy(x.data(), x.data() + x.size(), slot.x.begin() + std::ptrdiff_t(3 * e.node_offset));
    if (guess) {
      std::copy(guess->begin() + std::ptrdiff_t(3 * e.node_offset),
                guess->begin() + std::ptrdiff_t(3 * (e.node_offset + e.n_nodes)),
                slot.v.begin() + std::ptrdiff_t(3 * e.node_offset));
    } else {
      const Eigen::Matrix3Xd v = sys.velocities(p);
      std::copy(v.data(), v.data() + v.size(), slot.v.begin() + std::ptrdiff_t(3 * e.node_offset));
    }
    const Pose pose = sys.pose(p);
    const Eigen::Quaterniond q(pose.rotation);
    proto::BodyFrame& f = slot.frames[std::size_t(p)];
    const Vec3 V = sys.linear_momentum(p) / scene_.mass(p);
    for (int a = 0; a < 3; ++a) {
      f.centre[a] = pose.centre[a];
      f.velocity[a] = V[a];
      f.omega[a] = 0.0;  // not used by the fluid: the node velocities carry the rotation
    }
    f.orientation[0] = q.w();
    f.orientation[1] = q.x();
    f.orientation[2] = q.y();
    f.orientation[3] = q.z();
  }
  ep_->publish_surface(control);
}

void SolidParticipant::receive_loads() {
  auto t0 = clock_type::now();
  const proto::TractionView tv = ep_->receive_tractions(step_);
  wait_s_ += since(t0);
  loads_.take(tv, step_, xs_);
}

/// Iterated scheme: the fluid saw the velocities of the step's start; repeat the step with the
/// velocities the solid ends it with until they agree. The explicit scheme steps the scene in place
/// in advance(); only iterating needs the trial copy.
void SolidParticipant::iterate() {
  auto trial_step = [&] {
    trial_ = scene_.system;
    const auto t = clock_type::now();
    contact_.step(trial_, loads_.forces(), step_);
    solve_s_ += since(t);
  };
  trial_step();
  iteration_.start(interface_velocities(scene_, scene_.system));
  for (;;) {
    const auto verdict = iteration_.answer(interface_velocities(scene_, trial_));
    if (verdict == proto::InterfaceIteration::Verdict::Limit) ++unconverged_;
    if (verdict != proto::InterfaceIteration::Verdict::Again) break;
    const std::vector<double> guess(iteration_.guess().begin(), iteration_.guess().end());
    publish_surface(proto::kIterate, &guess);
    receive_loads();
    trial_step();
  }
  exchanges_ += iteration_.exchanges();
}

/// Diagnostics rows and surface output at their cadence; the volume guard on each row.
void SolidParticipant::observe() {
  if (step_ % cadence_.diagnostics == 0) {
    const auto rows = diagnostics_.record(step_, xs_, loads_, contact_.forces());
    if (ctx_.status.wants_metric() && !rows.empty()) ctx_.status.set_metric(key_metric(rows[0]));
    auto bad = volume_loss(rows, scene_, guards_, step_);
    if (!bad) bad = energy_growth(diagnostics_, scene_.size(), growth_, step_);
    if (bad) {
      writer_.write(scene_.system, step_, loads_.forces());  // still finite: the state that failed
      throw *bad;
    }
  }
  if (cadence_.output > 0 && step_ % cadence_.output == 0)
    writer_.write(scene_.system, step_, loads_.forces());
}

void SolidParticipant::advance() {
  if (cfg_.iterated) {
    scene_.system = std::move(trial_);
  } else {
    const auto t = clock_type::now();
    contact_.step(scene_.system, loads_.forces(), step_);
    solve_s_ += since(t);
  }
  step_ += k_;
  if (auto bad = broken_state(scene_, guards_, step_, step_ - k_)) {
    writer_.write(last_good_, step_ - k_, loads_.forces());
    throw *bad;
  }
  // Between Lees-Edwards faces a particle that left through one re-enters from the other side.
  wrap_.apply(scene_.system, step_);
  last_good_ = scene_.system;
  last_good_step_ = step_;
}

/// After a failure: the diagnostics so far and, when the peer or the exchange broke, the last
/// good surfaces (a blow-up has written the state it names already).
void SolidParticipant::keep_last_good(bool unstable) {
  if (!unstable) {
    try {
      writer_.write(last_good_, last_good_step_, {});
    } catch (const std::exception&) {
    }
  }
  try {
    diagnostics_.write_csv(ctx_.folder.dir() / "particles.csv");
  } catch (const std::exception&) {
  }
}

json particle_summary(const CoupledScene& scene, const ParticleDiagnostics& d, long p, long from) {
  const Body& b = scene.bodies[std::size_t(p)];
  auto mean = [&](auto f) { return d.mean(p, from, f); };
  const double vol = mean([](const ParticleRow& r) { return r.volume; });
  return {{"kind", b.membrane ? "membrane" : "solid"},
          {"volume_initial", b.volume0},
          {"volume_change", vol / b.volume0 - 1.0},
          {"taylor_D", mean([](const ParticleRow& r) { return r.D; })},
          {"inclination_deg", mean([](const ParticleRow& r) { return r.inclination_deg; })},
          {"velocity",
           {mean([](const ParticleRow& r) { return r.velocity.x(); }),
            mean([](const ParticleRow& r) { return r.velocity.y(); }),
            mean([](const ParticleRow& r) { return r.velocity.z(); })}},
          {"omega_z", mean([](const ParticleRow& r) { return r.omega.z(); })},
          {"S12", mean([](const ParticleRow& r) { return r.stresslet(0, 1); })},
          {"mean_radius_change",
           mean([](const ParticleRow& r) { return r.mean_radius; }) - b.mean_radius0}};
}

coupling::RunResult SolidParticipant::report() {
  coupling::RunResult res;
  res.status = status_;
  res.steps = step_;
  json& m = res.metrics;
  m["types"] = type_info_;
  m["viscosity"] = flow_.viscosity;
  m["interior_viscosity"] = flow_.interior_viscosity;
  m["shear_rate"] = flow_.shear_rate;
  if (wrap_.active()) m["lees_edwards_crossings"] = wrap_.crossings();
  m["seconds_solid"] = solve_s_;
  m["seconds_waiting_for_fluid"] = wait_s_;
  m.update(proto::scheme_metrics(cfg_, step_ > 0 ? double(exchanges_) / double(step_ / k_) : 0.0));
  if (cfg_.iterated) {
    m["unconverged_steps"] = unconverged_;
    if (unconverged_ > 0)
      ctx_.folder.log().warn(std::to_string(unconverged_) +
                             " coupling steps did not converge within "
                             "coupling.max_iterations = " +
                             std::to_string(cfg_.max_iterations) + " (tolerance " +
                             std::to_string(cfg_.tolerance) + ")");
  }
  m["near_contact"] = contact_.report();
  if (!scene_.packing.is_null()) m["packing"] = scene_.packing;
  m["average_window"] = {cadence_.average_from, step_};
  if (flow_.shear_rate != 0.0 && scene_.size() > 0) {
    const auto series = bulk_stress_series(diagnostics_.rows(), flow_);
    write_bulk_stress_csv(ctx_.folder.dir() / "bulk_stress.csv", series);
    m["bulk_stress"] = bulk_stress_report(series, cadence_.average_from, flow_);
  }
  json parts = json::array();
  for (long p = 0; p < scene_.size(); ++p)
    parts.push_back(particle_summary(scene_, diagnostics_, p, cadence_.average_from));
  m["particles"] = parts;
  const CoupledStudy* study = coupled_study(ctx_.c);
  if (res.status == "ok" && study) {
    m["study"] = to_string(study->id);
    const auto& g = ctx_.c.table("solid").reals("gravity");
    study->evaluate({ctx_.c, scene_, diagnostics_, parts[0], flow_, Vec3(g[0], g[1], g[2]),
                     cadence_.average_from},
                    m);
  }
  return res;
}

}  // namespace

coupling::RunResult run_solid_coupled(coupling::RunContext& ctx) {
  SolidParticipant solid(ctx);
  return solid.run();
}

}  // namespace lbfea::solid
