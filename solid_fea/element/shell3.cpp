#include "solid_fea/element/shell3.hpp"

#include <Eigen/Geometry>

namespace lbfea::solid {

namespace {

using Vec2 = Eigen::Vector2d;

struct Tri {
  std::array<Vec2, 3> p;
  double area;
  std::array<double, 3> b, c;  // dL_i/dx = b_i / 2A, dL_i/dy = c_i / 2A
};

Tri make_tri(const std::array<Vec2, 3>& p) {
  Tri t{p, 0, {}, {}};
  for (int i = 0; i < 3; ++i) {
    int j = (i + 1) % 3, k = (i + 2) % 3;
    t.b[i] = p[j].y() - p[k].y();
    t.c[i] = p[k].x() - p[j].x();
  }
  t.area = 0.5 * (t.b[0] * t.c[1] - t.b[1] * t.c[0]);
  return t;
}

Eigen::Matrix3d plane_stress(const Elastic& m) {
  Eigen::Matrix3d D;
  D << 1, m.nu, 0, m.nu, 1, 0, 0, 0, (1 - m.nu) / 2;
  return D * (m.E / (1 - m.nu * m.nu));
}

}  // namespace

Eigen::Matrix3d shell_frame(const std::array<Vec3, 3>& x) {
  Vec3 e1 = (x[1] - x[0]).normalized();
  Vec3 e3 = (x[1] - x[0]).cross(x[2] - x[0]).normalized();
  Vec3 e2 = e3.cross(e1);
  Eigen::Matrix3d R;
  R.row(0) = e1;
  R.row(1) = e2;
  R.row(2) = e3;
  return R;
}

Eigen::Matrix<double, 6, 6> cst_stiffness(const std::array<Vec2, 3>& p, const Elastic& m,
                                          double t) {
  Tri tr = make_tri(p);
  Eigen::Matrix<double, 3, 6> B = Eigen::Matrix<double, 3, 6>::Zero();
  for (int i = 0; i < 3; ++i) {
    double nx = tr.b[i] / (2 * tr.area), ny = tr.c[i] / (2 * tr.area);
    B(0, 2 * i) = nx;
    B(1, 2 * i + 1) = ny;
    B(2, 2 * i) = ny;
    B(2, 2 * i + 1) = nx;
  }
  return t * tr.area * B.transpose() * plane_stress(m) * B;
}

Eigen::Matrix<double, 9, 9> dkt_stiffness(const std::array<Vec2, 3>& p, const Elastic& m,
                                          double t) {
  // Slopes beta = (w_x, w_y) interpolated quadratically on the 6-node triangle (corners 0..2,
  // mid-sides 3: 1-2, 4: 2-0, 5: 0-1). Kirchhoff constraints express the 12 nodal slopes through
  // the 9 DOF (w_i, theta_x_i, theta_y_i): at the corners w_x = -theta_y, w_y = theta_x (a rotation
  // vector theta moves a fibre at height z by theta x z e_z); at a mid-side the tangential slope is
  // that of the cubic w along the edge, the normal slope the mean of the corners'.
  Tri tr = make_tri(p);
  Eigen::Matrix<double, 12, 9> T = Eigen::Matrix<double, 12, 9>::Zero();
  auto corner_slope = [](int) {  // 2x3 map (w, tx, ty) of a node -> (w_x, w_y), the same at each
    Eigen::Matrix<double, 2, 3> S;
    S << 0, 0, -1, 0, 1, 0;
    return S;
  };
  for (int i = 0; i < 3; ++i) T.block<2, 3>(2 * i, 3 * i) = corner_slope(i);
  static constexpr int edge[3][2] = {{1, 2}, {2, 0}, {0, 1}};
  for (int k = 0; k < 3; ++k) {
    int i = edge[k][0], j = edge[k][1];
    Vec2 d = p[j] - p[i];
    double l = d.norm();
    Vec2 s = d / l, n(-s.y(), s.x());
    // Rows mapping the 9 DOF to corner slopes along s and n.
    Eigen::Matrix<double, 1, 9> ws_i = Eigen::Matrix<double, 1, 9>::Zero(), ws_j = ws_i,
                                wn_i = ws_i, wn_j = ws_i, w_i = ws_i, w_j = ws_i;
    ws_i.segment<3>(3 * i) = s.transpose() * corner_slope(i);
    ws_j.segment<3>(3 * j) = s.transpose() * corner_slope(j);
    wn_i.segment<3>(3 * i) = n.transpose() * corner_slope(i);
    wn_j.segment<3>(3 * j) = n.transpose() * corner_slope(j);
    w_i(3 * i) = 1;
    w_j(3 * j) = 1;
    Eigen::Matrix<double, 1, 9> ws_mid = 1.5 / l * (w_j - w_i) - 0.25 * (ws_i + ws_j);
    Eigen::Matrix<double, 1, 9> wn_mid = 0.5 * (wn_i + wn_j);
    T.row(2 * (3 + k)) = s.x() * ws_mid + n.x() * wn_mid;
    T.row(2 * (3 + k) + 1) = s.y() * ws_mid + n.y() * wn_mid;
  }
  // Curvatures (beta_x,x, beta_y,y, beta_x,y + beta_y,x) from the quadratic shape functions,
  // integrated with the 3 mid-side points (exact: the integrand is quadratic).
  Eigen::Matrix3d D = plane_stress(m) * (t * t * t / 12.0);
  Eigen::Matrix<double, 12, 12> Kb = Eigen::Matrix<double, 12, 12>::Zero();
  const double gauss[3][3] = {{0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}};
  for (const auto& L : gauss) {
    double dLx[3], dLy[3];
    for (int i = 0; i < 3; ++i) {
      dLx[i] = tr.b[i] / (2 * tr.area);
      dLy[i] = tr.c[i] / (2 * tr.area);
    }
    double dNx[6], dNy[6];
    for (int i = 0; i < 3; ++i) {
      dNx[i] = (4 * L[i] - 1) * dLx[i];
      dNy[i] = (4 * L[i] - 1) * dLy[i];
    }
    for (int k = 0; k < 3; ++k) {
      int i = edge[k][0], j = edge[k][1];
      dNx[3 + k] = 4 * (L[i] * dLx[j] + L[j] * dLx[i]);
      dNy[3 + k] = 4 * (L[i] * dLy[j] + L[j] * dLy[i]);
    }
    Eigen::Matrix<double, 3, 12> B = Eigen::Matrix<double, 3, 12>::Zero();
    for (int a = 0; a < 6; ++a) {
      B(0, 2 * a) = dNx[a];
      B(1, 2 * a + 1) = dNy[a];
      B(2, 2 * a) = dNy[a];
      B(2, 2 * a + 1) = dNx[a];
    }
    Kb += (tr.area / 3.0) * B.transpose() * D * B;
  }
  return T.transpose() * Kb * T;
}

Mat18 shell_stiffness(const std::array<Vec3, 3>& x, const ShellSection& s) {
  Eigen::Matrix3d R = shell_frame(x);
  std::array<Vec2, 3> p;
  for (int i = 0; i < 3; ++i) {
    Vec3 l = R * (x[i] - x[0]);
    p[i] = {l.x(), l.y()};
  }
  const double t = s.thickness;
  Mat18 K = Mat18::Zero();
  auto Km = cst_stiffness(p, s.material, t);
  auto Kb = dkt_stiffness(p, s.material, t);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) K(6 * i + a, 6 * j + b) += Km(2 * i + a, 2 * j + b);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) K(6 * i + 2 + a, 6 * j + 2 + b) += Kb(3 * i + a, 3 * j + b);
    }
  // Drilling: g_i . u = theta_z,i - omega, omega = (v_x - u_y) / 2 of the CST field.
  Tri tr = make_tri(p);
  const double kd = s.drilling * s.material.E * t * tr.area;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix<double, 18, 1> g = Eigen::Matrix<double, 18, 1>::Zero();
    g(6 * i + 5) = 1;
    for (int a = 0; a < 3; ++a) {
      g(6 * a + 1) -= 0.5 * tr.b[a] / (2 * tr.area);  // - (1/2) dN_a/dx * v_a
      g(6 * a + 0) += 0.5 * tr.c[a] / (2 * tr.area);  // + (1/2) dN_a/dy * u_a
    }
    K += kd * g * g.transpose();
  }
  Mat18 Tm = Mat18::Zero();
  for (int b = 0; b < 6; ++b) Tm.block<3, 3>(3 * b, 3 * b) = R;
  return Tm.transpose() * K * Tm;
}

Mat18 shell_mass(const std::array<Vec3, 3>& x, const ShellSection& s, MassKind kind) {
  const double area = 0.5 * (x[1] - x[0]).cross(x[2] - x[0]).norm();
  const double m = s.material.rho * s.thickness * area;
  const double rot = m / 3.0 * s.thickness * s.thickness / 12.0;
  Mat18 M = Mat18::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double mij =
          kind == MassKind::Lumped ? (i == j ? m / 3.0 : 0.0) : (i == j ? m / 6.0 : m / 12.0);
      for (int a = 0; a < 3; ++a) M(6 * i + a, 6 * j + a) = mij;
    }
    for (int a = 3; a < 6; ++a) M(6 * i + a, 6 * i + a) = rot;
  }
  return M;
}

}  // namespace lbfea::solid
