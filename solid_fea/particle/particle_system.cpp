#include "solid_fea/particle/particle_system.hpp"

#include <omp.h>

#include <algorithm>
#include <stdexcept>

namespace lbfea::solid {

FeParticleType::FeParticleType(std::string name, FeModel model,
                               std::vector<std::array<int, 3>> surface, FeTypeOptions options)
    : name_(std::move(name)),
      model_(std::move(model)),
      surface_(std::move(surface)),
      options_(options) {
  // Centre of mass at the origin: assemble once to get node masses, shift, then assemble again
  // (the matrices are translation invariant, so the first K/M are reused).
  M_ = assemble_mass(model_, options_.mass);
  std::vector<double> m = node_masses(model_, M_);
  double total = 0;
  offset_.setZero();
  for (std::size_t i = 0; i < m.size(); ++i) {
    total += m[i];
    offset_ += m[i] * model_.nodes[i];
  }
  offset_ /= total;
  for (auto& x : model_.nodes) x -= offset_;
  K_ = assemble_stiffness(model_);
  stepper_ =
      std::make_unique<NewmarkStepper>(K_, M_, options_.damping, options_.newmark, options_.solver);
  if (stepper_->solver().status() != SolverStatus::Ok)
    throw std::runtime_error(
        "particle type " + name_ +
        ": Newmark matrix K' cannot be factorised: " + stepper_->solver().message());
  std::vector<double> rotary;
  if (model_.dofs_per_node() == 6)
    for (std::size_t i = 0; i < model_.nodes.size(); ++i)
      rotary.push_back(M_.coeff(6 * i + 3, 6 * i + 3));
  fit_ = FrameFit(model_.nodes, std::move(m), std::move(rotary));
  if (options_.corotational) {
    if (model_.kind != ElementKind::Shell3)
      throw std::invalid_argument("particle type " + name_ +
                                  ": corotational elements are implemented for shells only");
    corotation_ = std::make_unique<const CorotatedShells>(model_);
  }
}

RigidParticleType RigidParticleType::solid_of(std::string name, SurfaceMesh s, double rho) {
  // Volume integrals of a closed surface by tetrahedra from the origin (exact for polyhedra).
  double V = 0;
  Vec3 first = Vec3::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of x x^T
  for (const auto& t : s.triangles) {
    const Vec3 &a = s.nodes[t[0]], &b = s.nodes[t[1]], &c = s.nodes[t[2]];
    double v = a.dot(b.cross(c)) / 6.0;
    V += v;
    first += v * (a + b + c) / 4.0;
    // Second moment of a tet with a vertex at the origin: v/20 (sum_i x_i x_i^T + (sum x)(sum
    // x)^T).
    Vec3 sum = a + b + c;
    second += v / 20.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (!(V > 0))
    throw std::invalid_argument("rigid particle " + name +
                                ": the surface must be closed and outward");
  Vec3 com = first / V;
  for (auto& x : s.nodes) x -= com;
  second = second - V * com * com.transpose();
  RigidParticleType r;
  r.name = std::move(name);
  r.surface = std::move(s);
  r.mass = rho * V;
  r.inertia = rho * (second.trace() * Eigen::Matrix3d::Identity() - second);
  return r;
}

int ParticleSystem::add_type(std::shared_ptr<const FeParticleType> type) {
  const double type_dt = type->stepper().params().dt;
  if (dt_ == 0) dt_ = type_dt;
  if (type_dt != dt_)
    throw std::invalid_argument("particle type " + type->name() +
                                " is factorised for dt = " + std::to_string(type_dt) +
                                ", the system steps with dt = " + std::to_string(dt_));
  fe_.push_back({std::move(type), {}, {}, {}, {}, false});
  fe_ids_.emplace_back();
  type_group_.push_back(static_cast<int>(fe_.size()) - 1);
  return static_cast<int>(type_group_.size()) - 1;
}

int ParticleSystem::add_type(RigidParticleType type) {
  rigid_.push_back({std::move(type), {}, {}, {}, {}, {}, {}, {}});
  rigid_ids_.emplace_back();
  type_group_.push_back(-static_cast<int>(rigid_.size()));
  return static_cast<int>(type_group_.size()) - 1;
}

int ParticleSystem::add_particle(int type, const ParticleInit& init) {
  if (type < 0 || type >= static_cast<int>(type_group_.size()))
    throw std::out_of_range("unknown particle type");
  const int g = type_group_[type];
  Pose pose{init.position, rotation_from_vector(init.rotation)};
  const long id = size();
  if (g >= 0) {
    FeGroup& G = fe_[g];
    const FeModel& model = G.type->model();
    const long n = model.dofs(), col = static_cast<long>(G.poses.size());
    const int dpn = model.dofs_per_node();
    auto grow = [&](RowBlock& B) {
      RowBlock old = B;
      B.setZero(n, col + 1);
      if (col > 0) B.leftCols(col) = old;
    };
    grow(G.state.x);
    grow(G.state.v);
    grow(G.state.a);
    grow(G.force);
    (void)dpn;
    const FrameFit& fit = G.type->frame_fit();
    G.rigid.push_back({fit.total * init.velocity,
                       pose.rotation * fit.J * pose.rotation.transpose() * init.angular_velocity});
    G.poses.push_back(pose);
    G.accelerations_ready = false;
    fe_ids_[g].push_back(id);
    particles_.push_back({true, g, col});
  } else {
    RigidGroup& G = rigid_[-1 - g];
    const long col = static_cast<long>(G.poses.size());
    G.poses.push_back(pose);
    G.velocity.push_back(init.velocity);
    Eigen::Matrix3d I_lab = pose.rotation * G.type.inertia * pose.rotation.transpose();
    G.angular_momentum.push_back(I_lab * init.angular_velocity);
    if (G.type.tether) {
      // Tethered: only the axial part of the initial velocity; no spin.
      const Vec3 axis = pose.rotation * G.type.tether->axis.normalized();
      G.anchor.push_back(init.position);
      G.s.push_back(0.0);
      G.sdot.push_back(axis.dot(init.velocity));
      G.sddot.push_back(-G.type.tether->damping * G.sdot.back() / G.type.mass);
      G.velocity.back() = axis * G.sdot.back();
      G.angular_momentum.back().setZero();
    }
    rigid_ids_[-1 - g].push_back(id);
    particles_.push_back({false, -1 - g, col});
  }
  return static_cast<int>(id);
}

double ParticleSystem::dt() const {
  return dt_;
}

void ParticleSystem::step(const std::vector<NodalForces>& forces) {
  if (!(dt_ > 0))
    throw std::logic_error("ParticleSystem::step: no time step (give dt or add an FE type)");
  if (!forces.empty() && static_cast<long>(forces.size()) != size())
    throw std::invalid_argument(
        "ParticleSystem::step needs one NodalForces per particle (or none)");
  for (std::size_t g = 0; g < fe_.size(); ++g) step_fe(fe_[g], forces, fe_ids_[g]);
  for (std::size_t g = 0; g < rigid_.size(); ++g) step_rigid(rigid_[g], forces, rigid_ids_[g]);
  time_ += dt();
}

namespace {

// Deformed inertia and deformation angular momentum of column c (body axes).
struct DeformedMass {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  Vec3 h = Vec3::Zero();   // sum m p x v + I w
  Vec3 mv = Vec3::Zero();  // sum m v
};

DeformedMass deformed_mass(const FrameFit& fit, const StateBlocks& s, long c, int dpn) {
  DeformedMass d;
  for (std::size_t i = 0; i < fit.X.size(); ++i) {
    const long r = dpn * static_cast<long>(i);
    const Vec3 p = fit.X[i] + Vec3(s.x(r, c), s.x(r + 1, c), s.x(r + 2, c));
    const Vec3 v(s.v(r, c), s.v(r + 1, c), s.v(r + 2, c));
    d.J += fit.m[i] * (p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose());
    d.h += fit.m[i] * p.cross(v);
    d.mv += fit.m[i] * v;
    if (dpn == 6) {
      d.J += fit.rotary[i] * Eigen::Matrix3d::Identity();
      d.h += fit.rotary[i] * Vec3(s.v(r + 3, c), s.v(r + 4, c), s.v(r + 5, c));
    }
  }
  return d;
}

}  // namespace

ParticleSystem::FrameMotion ParticleSystem::frame_motion(const FeGroup& G, long c,
                                                         const Eigen::Matrix3d& R) const {
  const FrameFit& fit = G.type->frame_fit();
  const DeformedMass d = deformed_mass(fit, G.state, c, G.type->model().dofs_per_node());
  return {(R.transpose() * G.rigid[c].momentum - d.mv) / fit.total,
          d.J.ldlt().solve(R.transpose() * G.rigid[c].angular_momentum - d.h)};
}

void ParticleSystem::step_corotated(const CorotatedShells& co, FeGroup& G, long c0, long c1,
                                    bool first, NewmarkWorkspace& work) {
  // The load carries f_corot - K x at the step's end, so K' stays the linear one: first at the
  // Newmark predictor x + h v + h^2 a / 2, then, for each further pass, at the end of the pass
  // before (a fixed point; FeTypeOptions::corotation_passes). Never at the step's start alone:
  // a correction one step late is a restoring force that lags the motion, which feeds energy into
  // every mode (test Corotation.ACurledCellReleasedKeepsItsEnergy). The predictor's correction
  // depends on the start state only, so it is kept for re-solves from the same state
  // (FeGroup::CorotationCache; test Corotation.ACopyOfTheSystemStepsAsAFreshOne).
  using GroupCache = FeGroup::CorotationCache;
  const FeParticleType& T = *G.type;
  const double h = T.stepper().params().dt;
  const long n = G.state.x.rows();
  auto loads_at = [&](const RowBlock& x) {
    for (long c = c0; c < c1; ++c) {
      for (long r = 0; r < n; ++r) G.corotated(r, c) = G.force(r, c);
      G.element_strain[std::size_t(c)] =
          co.add_correction(x.data() + c, x.cols(), G.corotated.data() + c, G.corotated.cols());
    }
  };
  if (first) {
    loads_at(G.state.x);
    T.stepper().initial_acceleration(G.corotated, G.state, c0, c1);
  }
  // The step's start is copied only for the further passes, which step from it again.
  const bool again = T.options().corotation_passes > 0;
  for (long c = c0; c < c1; ++c)
    for (long r = 0; r < n; ++r) {
      if (again) {
        G.at_start.x(r, c) = G.state.x(r, c);
        G.at_start.v(r, c) = G.state.v(r, c);
        G.at_start.a(r, c) = G.state.a(r, c);
      }
      G.evaluate_at(r, c) = G.state.x(r, c) + h * G.state.v(r, c) + 0.5 * h * h * G.state.a(r, c);
    }
  // Pass 0, at the predictor: from the cache where this start state was seen (the near-contact
  // iteration's re-solves), else evaluated and kept.
  GroupCache& K = *G.corotation_cache;
  for (long c = c0; c < c1; ++c) {
    bool seen = K.valid[std::size_t(c)] != 0;
    for (long r = 0; seen && r < n; ++r)
      seen = K.start.x(r, c) == G.state.x(r, c) && K.start.v(r, c) == G.state.v(r, c) &&
             K.start.a(r, c) == G.state.a(r, c);
    if (!seen) {
      for (long r = 0; r < n; ++r) {
        K.correction(r, c) = 0.0;
        K.start.x(r, c) = G.state.x(r, c);
        K.start.v(r, c) = G.state.v(r, c);
        K.start.a(r, c) = G.state.a(r, c);
      }
      K.strain[std::size_t(c)] = co.add_correction(G.evaluate_at.data() + c, G.evaluate_at.cols(),
                                                   K.correction.data() + c, K.correction.cols());
      K.valid[std::size_t(c)] = 1;
    }
    for (long r = 0; r < n; ++r) G.corotated(r, c) = G.force(r, c) + K.correction(r, c);
    G.element_strain[std::size_t(c)] = K.strain[std::size_t(c)];
  }
  T.stepper().step(G.corotated, G.state, c0, c1, work);
  for (int pass = 1; pass <= T.options().corotation_passes; ++pass) {
    for (long c = c0; c < c1; ++c)
      for (long r = 0; r < n; ++r) {
        G.evaluate_at(r, c) = G.state.x(r, c);
        G.state.x(r, c) = G.at_start.x(r, c);
        G.state.v(r, c) = G.at_start.v(r, c);
        G.state.a(r, c) = G.at_start.a(r, c);
      }
    loads_at(G.evaluate_at);
    T.stepper().step(G.corotated, G.state, c0, c1, work);
  }
}

void ParticleSystem::step_fe(FeGroup& G, const std::vector<NodalForces>& forces,
                             const std::vector<long>& ids) {
  const long P = static_cast<long>(G.poses.size());
  if (P == 0) return;
  const FeParticleType& T = *G.type;
  const FeModel& model = T.model();
  const FrameFit& fit = T.frame_fit();
  const int dpn = model.dofs_per_node();
  const long nodes = static_cast<long>(model.nodes.size());
  const double h = T.stepper().params().dt;
  // At least 8 particles per thread: below that a thread's block is too narrow for the row
  // kernel and splitting costs more than it gains (bench-fea: 10 RBCs are slower on 2 threads).
  const int nthreads = static_cast<int>(std::clamp<long>(P / 8, 1, threads_));
  if (static_cast<int>(work_.size()) < nthreads) work_.resize(nthreads);
  std::vector<Vec3> net_force(P), net_torque(P);
  const bool first = !G.accelerations_ready;
  if (T.corotation() && G.corotated.cols() != P) {
    G.corotated.resize(G.force.rows(), P);
    G.evaluate_at.resize(G.force.rows(), P);
    G.at_start.resize(G.force.rows(), P);
    G.element_strain.assign(std::size_t(P), 0.0);
    auto cache = std::make_shared<FeGroup::CorotationCache>();
    cache->start.resize(G.force.rows(), P);
    cache->correction.resize(G.force.rows(), P);
    cache->strain.assign(std::size_t(P), 0.0);
    cache->valid.assign(std::size_t(P), 0);
    G.corotation_cache = std::move(cache);
  }
#pragma omp parallel num_threads(nthreads)
  {
    const int t = omp_get_thread_num();
    const long c0 = P * t / nthreads, c1 = P * (t + 1) / nthreads;
    // Loads: lab -> body frame, plus the rotating frame's inertial forces.
    for (long c = c0; c < c1; ++c) {
      const Pose& pose = G.poses[c];
      const Eigen::Matrix3d& R = pose.rotation;
      const Eigen::Matrix3d Rt = R.transpose();
      const NodalForces* f = forces.empty() ? nullptr : &forces[ids[c]];
      const bool has_f = f && f->force.cols() == nodes,
                 has_m = f && dpn == 6 && f->moment.cols() == nodes;
      const DeformedMass dm = deformed_mass(fit, G.state, c, dpn);
      Vec3 F = Vec3::Zero(), Tq = Vec3::Zero();
      for (long i = 0; i < nodes; ++i) {
        const long r = dpn * i;
        const Vec3 p = fit.X[i] + Vec3(G.state.x(r, c), G.state.x(r + 1, c), G.state.x(r + 2, c));
        if (has_f) {
          F += f->force.col(i);
          Tq += (R * p).cross(f->force.col(i));
        }
        if (has_m) Tq += f->moment.col(i);
      }
      const Vec3 W = dm.J.ldlt().solve(Rt * G.rigid[c].angular_momentum - dm.h);
      const Vec3 A = Rt * F / fit.total;
      const Vec3 Tb = Rt * Tq;
      const Vec3 alpha = dm.J.ldlt().solve(Tb - W.cross(dm.J * W));
      net_force[c] = F;
      net_torque[c] = Tq;
      for (long i = 0; i < nodes; ++i) {
        const long r = dpn * i;
        const Vec3 p = fit.X[i] + Vec3(G.state.x(r, c), G.state.x(r + 1, c), G.state.x(r + 2, c));
        const Vec3 v(G.state.v(r, c), G.state.v(r + 1, c), G.state.v(r + 2, c));
        Vec3 fb = has_f ? Vec3(Rt * f->force.col(i)) : Vec3::Zero();
        fb -= fit.m[i] * (A + alpha.cross(p) + W.cross(W.cross(p)) + 2 * W.cross(v));
        for (int k = 0; k < 3; ++k) G.force(r + k, c) = fb(k);
        if (dpn == 6) {
          Vec3 mb = has_m ? Vec3(Rt * f->moment.col(i)) : Vec3::Zero();
          mb -= fit.rotary[i] * alpha;
          for (int k = 0; k < 3; ++k) G.force(r + 3 + k, c) = mb(k);
        }
      }
    }
    if (const CorotatedShells* co = T.corotation()) {
      step_corotated(*co, G, c0, c1, first, work_[t]);
    } else {
      if (first) T.stepper().initial_acceleration(G.force, G.state, c0, c1);
      T.stepper().step(G.force, G.state, c0, c1, work_[t]);
    }
    for (long c = c0; c < c1; ++c) {
      // Rigid part: momenta from the net load; rotation by a midpoint update.
      Rigid& rg = G.rigid[c];
      Pose& pose = G.poses[c];
      const DeformedMass dm = deformed_mass(fit, G.state, c, dpn);
      const Vec3 L_half = rg.angular_momentum + 0.5 * h * net_torque[c];
      const Vec3 P_half = rg.momentum + 0.5 * h * net_force[c];
      const Vec3 W1 = dm.J.ldlt().solve(pose.rotation.transpose() * L_half - dm.h);
      const Eigen::Matrix3d R_half = pose.rotation * rotation_from_vector(0.5 * h * W1);
      const Vec3 W2 = dm.J.ldlt().solve(R_half.transpose() * L_half - dm.h);
      pose.centre += h * P_half / fit.total;
      pose.rotation = pose.rotation * rotation_from_vector(h * W2);
      rg.momentum += h * net_force[c];
      rg.angular_momentum += h * net_torque[c];
      // Mean displacement and mean angular displacement left in x go into the frame.
      const long stride = G.state.x.cols();
      Vec3 d, theta;
      fit.fit(G.state.x.data() + c, dpn, stride, d, theta);
      const Eigen::Matrix3d Q = rotation_from_vector(theta), Qt = Q.transpose();
      pose.centre += pose.rotation * d;
      pose.rotation = pose.rotation * Q;
      Vec3 mv = Vec3::Zero(), hv = Vec3::Zero();
      for (long i = 0; i < nodes; ++i) {
        const long r = dpn * i;
        const Vec3& X = fit.X[i];
        Vec3 xn =
            Qt * (X + Vec3(G.state.x(r, c), G.state.x(r + 1, c), G.state.x(r + 2, c)) - d) - X;
        for (int k = 0; k < 3; ++k) G.state.x(r + k, c) = xn(k);
        for (int part = 0; part < dpn / 3; ++part) {
          const long q = r + 3 * part;
          Vec3 v = Qt * Vec3(G.state.v(q, c), G.state.v(q + 1, c), G.state.v(q + 2, c));
          Vec3 a = Qt * Vec3(G.state.a(q, c), G.state.a(q + 1, c), G.state.a(q + 2, c));
          for (int k = 0; k < 3; ++k) {
            G.state.v(q + k, c) = v(k);
            G.state.a(q + k, c) = a(k);
          }
          if (part == 0) {
            mv += fit.m[i] * v;
          } else {
            for (int k = 0; k < 3; ++k) G.state.x(q + k, c) -= theta(k);
            hv += fit.rotary[i] * v;
          }
        }
      }
      // Mean and mean angular velocity left in v belong to the frame (P and L are totals, so
      // this only moves momentum between the two descriptions).
      const Vec3 dV = mv / fit.total;
      for (long i = 0; i < nodes; ++i) {
        const long r = dpn * i;
        hv += fit.m[i] *
              fit.X[i].cross(Vec3(G.state.v(r, c), G.state.v(r + 1, c), G.state.v(r + 2, c)) - dV);
      }
      const Vec3 dW = fit.J_inverse * hv;
      for (long i = 0; i < nodes; ++i) {
        const long r = dpn * i;
        const Vec3 rigid = dV + dW.cross(fit.X[i]);
        for (int k = 0; k < 3; ++k) G.state.v(r + k, c) -= rigid(k);
        if (dpn == 6)
          for (int k = 0; k < 3; ++k) G.state.v(r + 3 + k, c) -= dW(k);
      }
    }
  }
  G.accelerations_ready = true;
}

Vec3 ParticleSystem::angular_velocity(const RigidGroup& G, long c) const {
  const Eigen::Matrix3d& R = G.poses[c].rotation;
  return R * G.type.inertia.inverse() * R.transpose() * G.angular_momentum[c];
}

void ParticleSystem::step_rigid(RigidGroup& G, const std::vector<NodalForces>& forces,
                                const std::vector<long>& ids) {
  const double h = dt();
  if (G.type.tether) {
    const Tether& t = *G.type.tether;
    const double m = G.type.mass;
    for (std::size_t c = 0; c < G.poses.size(); ++c) {
      Pose& pose = G.poses[c];
      const Vec3 axis = pose.rotation * t.axis.normalized();
      double Fa = 0.0;
      if (!forces.empty())
        for (long i = 0; i < forces[ids[c]].force.cols(); ++i)
          Fa += axis.dot(forces[ids[c]].force.col(i));
      // Newmark on one degree of freedom, the load at the new time level (as the FE particles).
      double &s = G.s[c], &v = G.sdot[c], &a = G.sddot[c];
      const double s_pred = s + h * v + (0.5 - t.beta) * h * h * a,
                   v_pred = v + (1.0 - t.gamma) * h * a;
      const double a_new = (Fa - t.damping * v_pred - t.stiffness * s_pred) /
                           (m + t.gamma * h * t.damping + t.beta * h * h * t.stiffness);
      s = s_pred + t.beta * h * h * a_new;
      v = v_pred + t.gamma * h * a_new;
      a = a_new;
      pose.centre = G.anchor[c] + s * axis;
      G.velocity[c] = v * axis;
    }
    return;
  }
  for (std::size_t c = 0; c < G.poses.size(); ++c) {
    Pose& pose = G.poses[c];
    Vec3 F = Vec3::Zero(), T = Vec3::Zero();
    if (!forces.empty()) {
      const NodalForces& f = forces[ids[c]];
      for (long i = 0; i < f.force.cols(); ++i) {
        F += f.force.col(i);
        T += (pose.rotation * G.type.surface.nodes[i]).cross(f.force.col(i));
      }
      for (long i = 0; i < f.moment.cols(); ++i) T += f.moment.col(i);
    }
    G.velocity[c] += h * F / G.type.mass;
    G.angular_momentum[c] += h * T;
    if (G.type.held) continue;
    const Vec3 w = angular_velocity(G, static_cast<long>(c));
    pose.rotation = rotation_from_vector(h * w) * pose.rotation;
    pose.centre += h * G.velocity[c];
  }
}

const std::vector<std::array<int, 3>>& ParticleSystem::triangles(long p) const {
  const Slot& s = particles_.at(p);
  return s.fe ? fe_[s.group].type->surface() : rigid_[s.group].type.surface.triangles;
}

long ParticleSystem::node_count(long p) const {
  const Slot& s = particles_.at(p);
  return static_cast<long>(s.fe ? fe_[s.group].type->model().nodes.size()
                                : rigid_[s.group].type.surface.nodes.size());
}

const FeParticleType* ParticleSystem::fe_type(long p) const {
  const Slot& s = particles_.at(p);
  return s.fe ? fe_[s.group].type.get() : nullptr;
}

Pose ParticleSystem::pose(long p) const {
  const Slot& s = particles_.at(p);
  return s.fe ? fe_[s.group].poses[s.column] : rigid_[s.group].poses[s.column];
}

Eigen::Matrix3Xd ParticleSystem::positions(long p) const {
  const Slot& s = particles_.at(p);
  Eigen::Matrix3Xd r(3, node_count(p));
  if (s.fe) {
    const FeGroup& G = fe_[s.group];
    const int dpn = G.type->model().dofs_per_node();
    const Pose& P = G.poses[s.column];
    for (long i = 0; i < r.cols(); ++i) {
      Vec3 x(G.state.x(dpn * i, s.column), G.state.x(dpn * i + 1, s.column),
             G.state.x(dpn * i + 2, s.column));
      r.col(i) = P.centre + P.rotation * (G.type->frame_fit().X[i] + x);
    }
  } else {
    const RigidGroup& G = rigid_[s.group];
    for (long i = 0; i < r.cols(); ++i)
      r.col(i) = G.poses[s.column].centre + G.poses[s.column].rotation * G.type.surface.nodes[i];
  }
  return r;
}

Eigen::Matrix3Xd ParticleSystem::velocities(long p) const {
  const Slot& s = particles_.at(p);
  Eigen::Matrix3Xd u(3, node_count(p));
  if (s.fe) {
    const FeGroup& G = fe_[s.group];
    const int dpn = G.type->model().dofs_per_node();
    const Eigen::Matrix3d& R = G.poses[s.column].rotation;
    const FrameMotion fm = frame_motion(G, s.column, R);
    const FrameFit& fit = G.type->frame_fit();
    for (long i = 0; i < u.cols(); ++i) {
      const long r = dpn * i;
      const Vec3 p = fit.X[i] + Vec3(G.state.x(r, s.column), G.state.x(r + 1, s.column),
                                     G.state.x(r + 2, s.column));
      const Vec3 v(G.state.v(r, s.column), G.state.v(r + 1, s.column), G.state.v(r + 2, s.column));
      u.col(i) = R * (fm.velocity_body + fm.omega_body.cross(p) + v);
    }
  } else {
    const RigidGroup& G = rigid_[s.group];
    const Vec3 w = angular_velocity(G, s.column);
    for (long i = 0; i < u.cols(); ++i)
      u.col(i) =
          G.velocity[s.column] + w.cross(G.poses[s.column].rotation * G.type.surface.nodes[i]);
  }
  return u;
}

std::vector<ParticleSystem::StateCheck> ParticleSystem::check_state() const {
  std::vector<StateCheck> out(particles_.size());
  for (std::size_t g = 0; g < fe_.size(); ++g) {
    const FeGroup& G = fe_[g];
    const std::vector<long>& ids = fe_ids_[g];
    const long P = static_cast<long>(ids.size());
    std::vector<double> xmax(std::size_t(P), 0.0);
    // A NaN anywhere in a column turns its sum NaN (and an Inf, Inf or NaN): one flag per column.
    std::vector<double> sum(std::size_t(P), 0.0);
    for (const RowBlock* b : {&G.state.x, &G.state.v, &G.state.a})
      for (long r = 0; r < b->rows(); ++r) {
        const double* row = b->data() + r * b->cols();
        for (long c = 0; c < P; ++c) sum[std::size_t(c)] += row[c] * 0.0;
      }
    for (long r = 0; r < G.state.x.rows(); ++r) {
      const double* row = G.state.x.data() + r * G.state.x.cols();
      for (long c = 0; c < P; ++c)
        xmax[std::size_t(c)] = std::max(xmax[std::size_t(c)], std::abs(row[c]));
    }
    for (long c = 0; c < P; ++c) {
      StateCheck& k = out[std::size_t(ids[std::size_t(c)])];
      k.finite = sum[std::size_t(c)] == 0.0 && G.poses[std::size_t(c)].centre.allFinite() &&
                 G.poses[std::size_t(c)].rotation.allFinite() &&
                 G.rigid[std::size_t(c)].momentum.allFinite() &&
                 G.rigid[std::size_t(c)].angular_momentum.allFinite();
      k.max_displacement = xmax[std::size_t(c)];
      if (G.type->corotation() && G.element_strain.size() == std::size_t(P))
        k.max_element_strain = G.element_strain[std::size_t(c)];
    }
  }
  for (std::size_t g = 0; g < rigid_.size(); ++g) {
    const RigidGroup& G = rigid_[g];
    const std::vector<long>& ids = rigid_ids_[g];
    for (std::size_t c = 0; c < ids.size(); ++c) {
      StateCheck& k = out[std::size_t(ids[c])];
      k.finite = G.poses[c].centre.allFinite() && G.poses[c].rotation.allFinite() &&
                 G.velocity[c].allFinite() && G.angular_momentum[c].allFinite() &&
                 (G.s.empty() || (std::isfinite(G.s[c]) && std::isfinite(G.sdot[c])));
    }
  }
  return out;
}

Eigen::VectorXd ParticleSystem::body_displacement(long p) const {
  const Slot& s = particles_.at(p);
  if (!s.fe) return {};
  return fe_[s.group].state.x.col(s.column);
}

void ParticleSystem::set_body_state(long p, const Eigen::VectorXd& x, const Eigen::VectorXd& v) {
  const Slot& s = particles_.at(p);
  if (!s.fe) throw std::invalid_argument("set_body_state: rigid particles have no FE state");
  FeGroup& G = fe_[s.group];
  G.state.x.col(s.column) = x;
  G.state.v.col(s.column) = v;
  G.accelerations_ready = false;
}

void ParticleSystem::translate(long p, const Vec3& dx, const Vec3& dv) {
  const Slot& s = particles_.at(p);
  if (s.fe) {
    FeGroup& G = fe_[s.group];
    G.poses[s.column].centre += dx;
    // The frame velocity is (R^T P - sum m_i v_i) / m: the deformation velocities stay.
    G.rigid[s.column].momentum += G.type->frame_fit().total * dv;
    return;
  }
  RigidGroup& G = rigid_[s.group];
  G.poses[s.column].centre += dx;
  G.velocity[s.column] += dv;
  if (G.type.tether) G.anchor[s.column] += dx;
}

Eigen::VectorXd ParticleSystem::body_velocity_field(long p) const {
  // Lab velocities of every DOF, in body axes: frame motion plus deformation.
  const Slot& s = particles_.at(p);
  const FeGroup& G = fe_[s.group];
  const int dpn = G.type->model().dofs_per_node();
  const FrameFit& fit = G.type->frame_fit();
  const FrameMotion fm = frame_motion(G, s.column, G.poses[s.column].rotation);
  Eigen::VectorXd u = G.state.v.col(s.column);
  for (std::size_t i = 0; i < fit.X.size(); ++i) {
    const long r = dpn * static_cast<long>(i);
    const Vec3 pi = fit.X[i] + Vec3(G.state.x(r, s.column), G.state.x(r + 1, s.column),
                                    G.state.x(r + 2, s.column));
    u.segment<3>(r) += fm.velocity_body + fm.omega_body.cross(pi);
    if (dpn == 6) u.segment<3>(r + 3) += fm.omega_body;
  }
  return u;
}

Vec3 ParticleSystem::linear_momentum(long p) const {
  const Slot& s = particles_.at(p);
  if (!s.fe) return rigid_[s.group].type.mass * rigid_[s.group].velocity[s.column];
  const FeGroup& G = fe_[s.group];
  const int dpn = G.type->model().dofs_per_node();
  Eigen::VectorXd Mu = G.type->M() * body_velocity_field(p);
  Vec3 P = Vec3::Zero();
  for (long i = 0; i < node_count(p); ++i) P += Mu.segment<3>(dpn * i);
  return G.poses[s.column].rotation * P;
}

Vec3 ParticleSystem::angular_momentum(long p) const {
  const Slot& s = particles_.at(p);
  if (!s.fe) {
    const RigidGroup& G = rigid_[s.group];
    return G.angular_momentum[s.column] +
           G.poses[s.column].centre.cross(G.type.mass * G.velocity[s.column]);
  }
  const FeGroup& G = fe_[s.group];
  const int dpn = G.type->model().dofs_per_node();
  const Eigen::Matrix3d& R = G.poses[s.column].rotation;
  Eigen::VectorXd Mu = G.type->M() * body_velocity_field(p);
  Eigen::Matrix3Xd r = positions(p);
  Vec3 L = Vec3::Zero();
  for (long i = 0; i < node_count(p); ++i) {
    L += r.col(i).cross(R * Mu.segment<3>(dpn * i));
    if (dpn == 6) L += R * Mu.segment<3>(dpn * i + 3);
  }
  return L;
}

double ParticleSystem::kinetic_energy(long p) const {
  const Slot& s = particles_.at(p);
  if (!s.fe) {
    const RigidGroup& G = rigid_[s.group];
    return 0.5 * G.type.mass * G.velocity[s.column].squaredNorm() +
           0.5 * angular_velocity(G, s.column).dot(G.angular_momentum[s.column]);
  }
  const FeGroup& G = fe_[s.group];
  Eigen::VectorXd u = body_velocity_field(p);
  return 0.5 * u.dot(G.type->M() * u);
}

double ParticleSystem::strain_energy(long p) const {
  const Slot& s = particles_.at(p);
  if (!s.fe) {
    const RigidGroup& R = rigid_[s.group];
    if (!R.type.tether) return 0;
    const double d = R.s[s.column];
    return 0.5 * R.type.tether->stiffness * d * d;  // the spring's energy
  }
  const FeGroup& G = fe_[s.group];
  if (const CorotatedShells* co = G.type->corotation())
    return co->energy(G.state.x.data() + s.column, G.state.x.cols());
  Eigen::VectorXd x = G.state.x.col(s.column);
  return 0.5 * x.dot(G.type->K() * x);
}

}  // namespace lbfea::solid

namespace lbfea::solid {

namespace {

/// Poses as 12 doubles each (centre, then the rotation column-major).
std::vector<double> pack_poses(const std::vector<Pose>& poses) {
  std::vector<double> v;
  for (const Pose& p : poses) {
    v.insert(v.end(), p.centre.data(), p.centre.data() + 3);
    v.insert(v.end(), p.rotation.data(), p.rotation.data() + 9);
  }
  return v;
}
void unpack_poses(const std::vector<double>& v, std::vector<Pose>& poses) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::copy(v.begin() + std::ptrdiff_t(12 * i), v.begin() + std::ptrdiff_t(12 * i + 3),
              poses[i].centre.data());
    std::copy(v.begin() + std::ptrdiff_t(12 * i + 3), v.begin() + std::ptrdiff_t(12 * i + 12),
              poses[i].rotation.data());
  }
}
std::vector<double> pack_vec3(const std::vector<Vec3>& v) {
  std::vector<double> out;
  for (const Vec3& x : v) out.insert(out.end(), x.data(), x.data() + 3);
  return out;
}
void unpack_vec3(const coupling::checkpoint::Saved& in, const std::string& name,
                 std::vector<Vec3>& v) {
  std::vector<double> flat(3 * v.size());
  in.into(name, flat.data(), flat.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = Vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
}
void save_block(coupling::checkpoint::State& out, const std::string& name, const RowBlock& b) {
  out.array(name, std::span<const double>(b.data(), std::size_t(b.size())));
}
void restore_block(const coupling::checkpoint::Saved& in, const std::string& name, RowBlock& b) {
  in.into(name, b.data(), std::size_t(b.size()));
}

}  // namespace

void ParticleSystem::save(coupling::checkpoint::State& out, const std::string& prefix) const {
  out.value(prefix + "time", time_);
  for (std::size_t g = 0; g < fe_.size(); ++g) {
    const FeGroup& G = fe_[g];
    const std::string k = prefix + "fe" + std::to_string(g) + ".";
    save_block(out, k + "x", G.state.x);
    save_block(out, k + "v", G.state.v);
    save_block(out, k + "a", G.state.a);
    save_block(out, k + "force", G.force);
    out.array(k + "poses", pack_poses(G.poses));
    std::vector<Vec3> p, l;
    for (const Rigid& r : G.rigid) {
      p.push_back(r.momentum);
      l.push_back(r.angular_momentum);
    }
    out.array(k + "momentum", pack_vec3(p));
    out.array(k + "angular_momentum", pack_vec3(l));
    out.value(k + "accelerations_ready", std::uint8_t(G.accelerations_ready));
  }
  for (std::size_t g = 0; g < rigid_.size(); ++g) {
    const RigidGroup& G = rigid_[g];
    const std::string k = prefix + "rigid" + std::to_string(g) + ".";
    out.array(k + "poses", pack_poses(G.poses));
    out.array(k + "velocity", pack_vec3(G.velocity));
    out.array(k + "angular_momentum", pack_vec3(G.angular_momentum));
    out.array(k + "tether", G.s);
    out.array(k + "tether_rate", G.sdot);
    out.array(k + "tether_acceleration", G.sddot);
  }
}

void ParticleSystem::restore(const coupling::checkpoint::Saved& in, const std::string& prefix) {
  time_ = in.value<double>(prefix + "time");
  for (std::size_t g = 0; g < fe_.size(); ++g) {
    FeGroup& G = fe_[g];
    const std::string k = prefix + "fe" + std::to_string(g) + ".";
    restore_block(in, k + "x", G.state.x);
    restore_block(in, k + "v", G.state.v);
    restore_block(in, k + "a", G.state.a);
    restore_block(in, k + "force", G.force);
    std::vector<double> poses(12 * G.poses.size());
    in.into(k + "poses", poses.data(), poses.size());
    unpack_poses(poses, G.poses);
    std::vector<Vec3> p(G.rigid.size()), l(G.rigid.size());
    unpack_vec3(in, k + "momentum", p);
    unpack_vec3(in, k + "angular_momentum", l);
    for (std::size_t i = 0; i < G.rigid.size(); ++i) G.rigid[i] = {p[i], l[i]};
    G.accelerations_ready = in.value<std::uint8_t>(k + "accelerations_ready") != 0;
  }
  for (std::size_t g = 0; g < rigid_.size(); ++g) {
    RigidGroup& G = rigid_[g];
    const std::string k = prefix + "rigid" + std::to_string(g) + ".";
    std::vector<double> poses(12 * G.poses.size());
    in.into(k + "poses", poses.data(), poses.size());
    unpack_poses(poses, G.poses);
    unpack_vec3(in, k + "velocity", G.velocity);
    unpack_vec3(in, k + "angular_momentum", G.angular_momentum);
    in.into(k + "tether", G.s.data(), G.s.size());
    in.into(k + "tether_rate", G.sdot.data(), G.sdot.size());
    in.into(k + "tether_acceleration", G.sddot.data(), G.sddot.size());
  }
}

}  // namespace lbfea::solid
