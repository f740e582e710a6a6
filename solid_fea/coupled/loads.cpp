#include "solid_fea/coupled/loads.hpp"

#include <cmath>
#include <string>

#include <Eigen/Dense>

namespace lbfea::solid {

namespace proto = coupling::protocol;

LoadSettings read_load_settings(const coupling::CaseTable& s) {
  const auto& g = s.reals("gravity");
  return {proto::spreading_from(s.string("spreading"), s.where("spreading")), s.real("sigma_f"),
          Vec3(g[0], g[1], g[2])};
}

std::vector<double> centred_weights(const Eigen::Matrix3Xd& x, const Vec3& c) {
  // w_i = a + b . d_i, d_i = x_i - c:  n a + S . b = 1,  a S + M b = 0  (S = sum d_i, M = sum d_i
  // d_i^T).
  const long n = x.cols();
  Vec3 S = Vec3::Zero();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (long i = 0; i < n; ++i) {
    const Vec3 d = x.col(i) - c;
    S += d;
    M += d * d.transpose();
  }
  Eigen::Matrix4d A;
  A(0, 0) = double(n);
  A.block<1, 3>(0, 1) = S.transpose();
  A.block<3, 1>(1, 0) = S;
  A.block<3, 3>(1, 1) = M;
  const Eigen::Vector4d ab = A.fullPivLu().solve(Eigen::Vector4d(1.0, 0.0, 0.0, 0.0));
  std::vector<double> w(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) w[std::size_t(i)] = ab[0] + ab.tail<3>().dot(x.col(i) - c);
  return w;
}

Loads::Loads(const CoupledScene& scene, LoadSettings settings)
    : scene_(scene),
      settings_(settings),
      forces_(std::size_t(scene.size())),
      links_(std::size_t(scene.size())) {}

namespace {

void refuse_non_finite(const proto::TractionView& tv, long step) {
  // A non-finite force means the fluid blew up between its checks: stop before it reaches any
  // output.
  for (const proto::Link& l : tv.links)
    if (!std::isfinite(l.force[0]) || !std::isfinite(l.force[1]) || !std::isfinite(l.force[2]))
      throw coupling::NumericalInstability(
          "non-finite tractions", step, "particle " + std::to_string(l.particle),
          "the fluid's link forces hold NaN or Inf: the coupled step is "
          "unstable; the surfaces and particles.csv hold the last good state");
  for (double f : tv.nodal)
    if (!std::isfinite(f))
      throw coupling::NumericalInstability(
          "non-finite tractions", step, "a particle",
          "the fluid's nodal forces hold NaN or Inf: the coupled step is "
          "unstable; the surfaces and particles.csv hold the last good state");
}

}  // namespace

void Loads::take(const proto::TractionView& tv, long step,
                 const std::vector<Eigen::Matrix3Xd>& xs) {
  refuse_non_finite(tv, step);
  traffic_ = tv.traffic;
  for (auto& l : links_) l.clear();
  if (tv.traffic == proto::Traffic::Links)
    for (const proto::Link& l : tv.links) links_[l.particle].push_back(l);
  for (long p = 0; p < scene_.size(); ++p) {
    const auto& e = scene_.table.particles[std::size_t(p)];
    NodalForces& f = forces_[std::size_t(p)];
    f.force.setZero(3, scene_.system.node_count(p));
    std::span<double> out(f.force.data(), std::size_t(f.force.size()));
    const Eigen::Matrix3Xd& x = xs[std::size_t(p)];
    if (tv.traffic == proto::Traffic::Links)
      proto::spread_links(
          links_[std::size_t(p)],
          {{x.data(), std::size_t(x.size())}, scene_.bodies[std::size_t(p)].triangles},
          settings_.spreading, settings_.sigma_f, out);
    else
      std::copy(tv.nodal.begin() + std::ptrdiff_t(3 * e.node_offset),
                tv.nodal.begin() + std::ptrdiff_t(3 * (e.node_offset + e.n_nodes)), out.begin());
    add_gravity(p, x, f);
  }
}

void Loads::add_gravity(long p, const Eigen::Matrix3Xd& x, NodalForces& f) const {
  const Body& b = scene_.bodies[std::size_t(p)];
  const Vec3& g = settings_.gravity;
  if (g.squaredNorm() == 0 || !b.closed) return;
  // Buoyancy from the volume at the start: a rigid body keeps it, an FE solid's changes are of the
  // order of its small deformation.
  if (const FeParticleType* T = scene_.system.fe_type(p)) {
    const auto& nm = T->frame_fit().m;
    const double scale = b.displaces_fluid ? 1.0 - b.volume0 / T->frame_fit().total : 1.0;
    for (long i = 0; i < x.cols(); ++i) f.force.col(i) += scale * nm[std::size_t(i)] * g;
    return;
  }
  const RigidParticleType& R = *scene_.types[std::size_t(b.type)].rigid;
  const Vec3 net = (R.mass - b.volume0) * g;
  const std::vector<double> w = centred_weights(x, scene_.system.pose(p).centre);
  for (long i = 0; i < x.cols(); ++i) f.force.col(i) += w[std::size_t(i)] * net;
}

}  // namespace lbfea::solid

namespace lbfea::solid {

void save_nodal_forces(coupling::checkpoint::State& out, const std::string& name,
                       const std::vector<NodalForces>& forces) {
  std::vector<std::int64_t> cols;
  std::vector<double> flat;
  for (const NodalForces& f : forces)
    for (const Eigen::Matrix3Xd* m : {&f.force, &f.moment}) {
      cols.push_back(m->cols());
      flat.insert(flat.end(), m->data(), m->data() + m->size());
    }
  out.array(name + ".columns", cols);
  out.array(name + ".values", flat);
}

void restore_nodal_forces(const coupling::checkpoint::Saved& in, const std::string& name,
                          std::vector<NodalForces>& forces) {
  const auto cols = in.array<std::int64_t>(name + ".columns");
  const auto flat = in.array<double>(name + ".values");
  if (cols.size() != 2 * forces.size())
    throw coupling::InputError(in.file().string() + ": the checkpoint's " + name + " are of " +
                               std::to_string(cols.size() / 2) + " particles, this case has " +
                               std::to_string(forces.size()) + "; restart with its own case");
  std::size_t at = 0, k = 0;
  for (NodalForces& f : forces)
    for (Eigen::Matrix3Xd* m : {&f.force, &f.moment}) {
      m->resize(3, Eigen::Index(cols[k++]));
      if (at + std::size_t(m->size()) > flat.size())
        throw coupling::InputError(in.file().string() + ": the checkpoint's " + name +
                                   " are truncated");
      std::copy(flat.begin() + std::ptrdiff_t(at),
                flat.begin() + std::ptrdiff_t(at + std::size_t(m->size())), m->data());
      at += std::size_t(m->size());
    }
}

void Loads::save(coupling::checkpoint::State& out) const {
  save_nodal_forces(out, "solid.loads", forces_);
}

void Loads::restore(const coupling::checkpoint::Saved& in) {
  restore_nodal_forces(in, "solid.loads", forces_);
}

}  // namespace lbfea::solid
