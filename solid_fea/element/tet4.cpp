#include "solid_fea/element/tet4.hpp"

#include <Eigen/LU>

namespace lbfea::solid {

Eigen::Matrix<double, 6, 12> tet4_B(const std::array<Vec3, 4>& x, double* volume) {
  // Shape-function gradients from the inverse of [1 x y z] rows.
  Eigen::Matrix4d A;
  for (int i = 0; i < 4; ++i) A.row(i) << 1, x[i].x(), x[i].y(), x[i].z();
  Eigen::Matrix4d C = A.inverse();  // column i: coefficients of N_i
  if (volume) *volume = A.determinant() / 6.0;
  Eigen::Matrix<double, 6, 12> B = Eigen::Matrix<double, 6, 12>::Zero();
  for (int i = 0; i < 4; ++i) {
    double dx = C(1, i), dy = C(2, i), dz = C(3, i);
    B(0, 3 * i) = dx;
    B(1, 3 * i + 1) = dy;
    B(2, 3 * i + 2) = dz;
    B(3, 3 * i + 1) = dz;
    B(3, 3 * i + 2) = dy;
    B(4, 3 * i) = dz;
    B(4, 3 * i + 2) = dx;
    B(5, 3 * i) = dy;
    B(5, 3 * i + 1) = dx;
  }
  return B;
}

Eigen::Matrix<double, 6, 6> isotropic_D(const Elastic& m) {
  const double l = m.E * m.nu / ((1 + m.nu) * (1 - 2 * m.nu)), mu = m.E / (2 * (1 + m.nu));
  Eigen::Matrix<double, 6, 6> D = Eigen::Matrix<double, 6, 6>::Zero();
  D.topLeftCorner<3, 3>().setConstant(l);
  for (int i = 0; i < 3; ++i) {
    D(i, i) += 2 * mu;
    D(3 + i, 3 + i) = mu;
  }
  return D;
}

Mat12 tet4_stiffness(const std::array<Vec3, 4>& x, const Elastic& m) {
  double V = 0;
  auto B = tet4_B(x, &V);
  return std::abs(V) * B.transpose() * isotropic_D(m) * B;
}

Mat12 tet4_mass(const std::array<Vec3, 4>& x, const Elastic& m, MassKind kind) {
  double V = std::abs(tet_volume(x[0], x[1], x[2], x[3]));
  double total = m.rho * V;
  Mat12 M = Mat12::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double mij =
          kind == MassKind::Lumped ? (i == j ? total / 4 : 0.0) : total / 20 * (i == j ? 2 : 1);
      for (int a = 0; a < 3; ++a) M(3 * i + a, 3 * j + a) = mij;
    }
  return M;
}

}  // namespace lbfea::solid
