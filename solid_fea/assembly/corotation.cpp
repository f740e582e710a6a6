#include "solid_fea/assembly/corotation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace lbfea::solid {

namespace {

Eigen::Matrix3d exp_map(const Vec3& theta) {
  const double a = theta.norm();
  if (a == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, theta / a).toRotationMatrix();
}

Vec3 log_map(const Eigen::Matrix3d& R) {
  // v = sin(a) axis from the skew part, cos(a) from the trace. The deformation's turns theta_d
  // are mostly below 0.01 rad, where a / sin(a) = asin(s) / s has its series (the next term,
  // 35 s^8 / 1152, is under 1e-17); elsewhere atan2, and near pi Eigen's quaternion route.
  const Vec3 v(0.5 * (R(2, 1) - R(1, 2)), 0.5 * (R(0, 2) - R(2, 0)), 0.5 * (R(1, 0) - R(0, 1)));
  const double c = 0.5 * (R.trace() - 1), s2 = v.squaredNorm();
  if (c > 0 && s2 < 1e-4) return (1 + s2 / 6 + 3 * s2 * s2 / 40 + 5 * s2 * s2 * s2 / 112) * v;
  if (c > -0.9) {
    const double s = std::sqrt(s2);
    return (std::atan2(s, c) / s) * v;
  }
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d spin(const Vec3& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

Eigen::Matrix3d left_jacobian(const Vec3& theta) {
  const double a2 = theta.squaredNorm(), a = std::sqrt(a2);
  const Eigen::Matrix3d S = spin(theta);
  // Below a = 0.02 the series' next terms (a^6 / 40320, a^6 / 362880) are under round-off, and
  // the closed forms lose digits to cancellation.
  const bool small = a < 0.02;
  const double c1 = small ? 0.5 - a2 / 24 + a2 * a2 / 720 : (1 - std::cos(a)) / a2;
  const double c2 = small ? 1.0 / 6 - a2 / 120 + a2 * a2 / 5040 : (a - std::sin(a)) / (a2 * a);
  return Eigen::Matrix3d::Identity() + c1 * S + c2 * S * S;
}

Eigen::Matrix3d inverse_left_jacobian(const Vec3& theta) {
  const double a2 = theta.squaredNorm(), a = std::sqrt(a2);
  const Eigen::Matrix3d S = spin(theta);
  // The series to a^4 below 0.02 (next term a^6 / 1209600): theta_d, a deformation's turn, is
  // mostly there.
  const double c2 = a < 0.02 ? 1.0 / 12 + a2 / 720 + a2 * a2 / 30240
                             : 1 / a2 - (1 + std::cos(a)) / (2 * a * std::sin(a));
  return Eigen::Matrix3d::Identity() - 0.5 * S + c2 * S * S;
}

CorotatedShells::CorotatedShells(const FeModel& model) {
  if (model.kind != ElementKind::Shell3)
    throw std::invalid_argument("corotation is implemented for shell elements only");
  nodes_ = static_cast<long>(model.nodes.size());
  tri_.reserve(model.triangles.size());
  K_.reserve(model.triangles.size());
  for (const auto& t : model.triangles) {
    Element e;
    e.node = t;
    for (int i = 0; i < 3; ++i) e.X[i] = model.nodes[t[i]];
    e.frame = shell_frame(e.X);
    Eigen::Matrix2d edges;
    for (int k = 0; k < 2; ++k) edges.col(k) = (e.frame * (e.X[k + 1] - e.X[0])).head<2>();
    e.edges_inverse = edges.inverse();
    const Vec3 Xc = (e.X[0] + e.X[1] + e.X[2]) / 3;
    e.size = std::sqrt(
        ((e.X[0] - Xc).squaredNorm() + (e.X[1] - Xc).squaredNorm() + (e.X[2] - Xc).squaredNorm()) /
        3);
    tri_.push_back(e);
    K_.push_back(shell_stiffness(e.X, model.shell));
  }
}

CorotatedShells::Local CorotatedShells::local(std::size_t k, const double* x, long stride,
                                              const Nodal& nodal) const {
  const Element& e = tri_[k];
  Local l;
  for (int i = 0; i < 3; ++i) {
    l.jacobian[i] = &nodal.jacobian[std::size_t(e.node[i])];
    const long r = 6L * e.node[i];
    for (int d = 0; d < 6; ++d) l.linear(6 * i + d) = x[(r + d) * stride];
    l.p[i] = e.X[i] + l.linear.segment<3>(6 * i);
  }
  const std::array<Vec3, 3>& p = l.p;
  // R_e = E^T Rz(phi) E0: the current frame E (normal and first edge), turned in the plane by the
  // polar rotation phi of the in-plane deformation gradient F2 (current edges against the
  // reference ones, both in their own frames). A rigid turn Q gives E = E0 Q^T, F2 = I, R_e = Q.
  const Eigen::Matrix3d& E = l.frame = shell_frame(p);
  Eigen::Matrix2d edges;
  for (int j = 0; j < 2; ++j) edges.col(j) = (E * (p[j + 1] - p[0])).head<2>();
  const Eigen::Matrix2d& F2 = l.F2 = edges * e.edges_inverse;
  // cos phi, sin phi straight from F2 (phi = atan2(b, a)); a = b = 0 only for a triangle
  // turned inside out in its plane, which has no polar rotation: none is taken out.
  const double a = F2(0, 0) + F2(1, 1), b = F2(1, 0) - F2(0, 1), r = std::sqrt(a * a + b * b);
  Eigen::Matrix3d Rz = Eigen::Matrix3d::Identity();
  if (r > 0) {
    Rz(0, 0) = Rz(1, 1) = a / r;
    Rz(1, 0) = b / r;
    Rz(0, 1) = -Rz(1, 0);
  }
  l.rotation = E.transpose() * Rz * e.frame;
  const Vec3 pc = (p[0] + p[1] + p[2]) / 3, Xc = (e.X[0] + e.X[1] + e.X[2]) / 3;
  const Eigen::Matrix3d Rt = l.rotation.transpose();
  for (int i = 0; i < 3; ++i) {
    l.deformation.segment<3>(6 * i) = Rt * (p[i] - pc) - (e.X[i] - Xc);
    l.deformation.segment<3>(6 * i + 3) = log_map(Rt * nodal.turn[std::size_t(e.node[i])]);
  }
  return l;
}

Vec18 CorotatedShells::element_force(std::size_t k, const Local& l) const {
  const Vec18 fd = K_[k] * l.deformation;
  const Eigen::Matrix3d& R = l.rotation;
  const Vec3 pc = (l.p[0] + l.p[1] + l.p[2]) / 3;
  Vec18 f;
  Vec3 M = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vec3 force = R * fd.segment<3>(6 * i);
    const Vec3 moment =
        R * (inverse_left_jacobian(l.deformation.segment<3>(6 * i + 3)).transpose() *
             fd.segment<3>(6 * i + 3));
    M += (l.p[i] - pc).cross(force) + moment;
    f.segment<3>(6 * i) = force;
    f.segment<3>(6 * i + 3) = l.jacobian[i]->transpose() * moment;
  }
  // dOmega = sum_i G_i dp_i. In the plane (about the normal n): the polar angle's change under
  // the in-plane part of the edges' change, d(phi) = (a db - b da) / (a^2 + b^2) with
  // a = F11 + F22, b = F21 - F12, dF2 = P [de1 de2] Einv (P the current in-plane axes; the
  // frame's own turn about n cancels against phi's). Out of the plane: n x dn = n x dc / |c| with
  // c = e1 x e2.
  const Eigen::Matrix3d& E = l.frame;
  const Vec3 t1 = E.row(0).transpose(), t2 = E.row(1).transpose(), n = E.row(2).transpose();
  const Eigen::Matrix2d& F = l.F2;
  const Eigen::Matrix2d& Ei = tri_[k].edges_inverse;
  const double a = F(0, 0) + F(1, 1), b = F(1, 0) - F(0, 1), q = a * a + b * b;
  const Vec3 e1 = l.p[1] - l.p[0], e2 = l.p[2] - l.p[0];
  const double area2 = e1.cross(e2).norm();
  std::array<Eigen::Matrix3d, 3> G;
  for (int j = 0; j < 2; ++j) {  // edge j + 1: de1 (j = 0), de2 (j = 1)
    const Vec3 A = t1 * Ei(j, 0) + t2 * Ei(j, 1), B = t2 * Ei(j, 0) - t1 * Ei(j, 1);
    const Vec3 w = (a * B - b * A) / q;
    const Eigen::Matrix3d dc = j == 0 ? Eigen::Matrix3d(-spin(e2)) : spin(e1);
    G[j + 1] = n * w.transpose() + spin(n) * dc / area2;
  }
  G[0] = -G[1] - G[2];
  for (int i = 0; i < 3; ++i) f.segment<3>(6 * i) -= G[i].transpose() * M;
  return f;
}

template <class Visit>
void CorotatedShells::each_element(const double* x, long stride, Visit&& visit) const {
  Nodal nodal;
  nodal.turn.resize(std::size_t(nodes_));
  nodal.jacobian.resize(std::size_t(nodes_));
  for (long i = 0; i < nodes_; ++i) {
    Vec3 theta;
    for (int d = 0; d < 3; ++d) theta(d) = x[(6 * i + 3 + d) * stride];
    nodal.turn[std::size_t(i)] = exp_map(theta);
    nodal.jacobian[std::size_t(i)] = left_jacobian(theta);
  }
  for (std::size_t k = 0; k < tri_.size(); ++k) visit(k, local(k, x, stride, nodal));
}

double CorotatedShells::strain(std::size_t k, const Local& l) const {
  double u2 = 0;
  for (int i = 0; i < 3; ++i) u2 += l.deformation.segment<3>(6 * i).squaredNorm();
  return std::sqrt(u2 / 3) / tri_[k].size;
}

double CorotatedShells::max_strain(const double* x, long stride) const {
  double worst = 0;
  each_element(x, stride,
               [&](std::size_t k, const Local& l) { worst = std::max(worst, strain(k, l)); });
  return worst;
}

double CorotatedShells::add_correction(const double* x, long x_stride, double* force,
                                       long force_stride) const {
  double worst = 0;
  each_element(x, x_stride, [&](std::size_t k, const Local& l) {
    worst = std::max(worst, strain(k, l));
    const Vec18 f = element_force(k, l) - K_[k] * l.linear;
    for (int i = 0; i < 3; ++i) {
      const long r = 6L * tri_[k].node[i];
      for (int d = 0; d < 6; ++d) force[(r + d) * force_stride] -= f(6 * i + d);
    }
  });
  return worst;
}

double CorotatedShells::energy(const double* x, long stride) const {
  double U = 0;
  each_element(x, stride, [&](std::size_t k, const Local& l) {
    U += 0.5 * l.deformation.dot(K_[k] * l.deformation);
  });
  return U;
}

Eigen::VectorXd CorotatedShells::internal_force(const double* x, long stride) const {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(6 * nodes_);
  each_element(x, stride, [&](std::size_t k, const Local& l) {
    const Vec18 fe = element_force(k, l);
    for (int i = 0; i < 3; ++i) f.segment<6>(6L * tri_[k].node[i]) += fe.segment<6>(6 * i);
  });
  return f;
}

}  // namespace lbfea::solid
