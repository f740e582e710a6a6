#include "solid_fea/particle/body_frame.hpp"

#include <Eigen/LU>
#include <stdexcept>

namespace lbfea::solid {

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& theta) {
  const double a = theta.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, theta / a).toRotationMatrix();
}

FrameFit::FrameFit(std::vector<Eigen::Vector3d> X_, std::vector<double> m_,
                   std::vector<double> rotary_)
    : X(std::move(X_)), m(std::move(m_)), rotary(std::move(rotary_)) {
  for (std::size_t i = 0; i < X.size(); ++i) {
    total += m[i];
    J += m[i] * (X[i].squaredNorm() * Eigen::Matrix3d::Identity() - X[i] * X[i].transpose());
    if (!rotary.empty()) J += rotary[i] * Eigen::Matrix3d::Identity();
  }
  if (!(total > 0)) throw std::invalid_argument("a particle type needs positive mass");
  J_inverse = J.inverse();
}

void FrameFit::fit(const double* x, long dof_stride, long elem_stride, Eigen::Vector3d& d,
                   Eigen::Vector3d& theta) const {
  // dof_stride: distance between nodes (dofs_per_node rows); elem_stride: between rows.
  d.setZero();
  for (std::size_t i = 0; i < X.size(); ++i)
    for (int k = 0; k < 3; ++k)
      d(k) += m[i] * x[(dof_stride * static_cast<long>(i) + k) * elem_stride];
  d /= total;
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < X.size(); ++i) {
    Eigen::Vector3d u;
    for (int k = 0; k < 3; ++k)
      u(k) = x[(dof_stride * static_cast<long>(i) + k) * elem_stride] - d(k);
    h += m[i] * X[i].cross(u);
  }
  theta = J_inverse * h;
}

}  // namespace lbfea::solid
