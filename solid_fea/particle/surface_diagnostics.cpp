#include "solid_fea/particle/surface_diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace lbfea::solid {

namespace {
Eigen::Vector3d node(std::span<const double> xyz, std::int32_t i) {
  return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
}
}  // namespace

SurfaceMeasures measure_surface(std::span<const double> xyz, std::span<const std::int32_t> tri) {
  SurfaceMeasures m;
  const std::size_t nt = tri.size() / 3;
  if (nt == 0) return m;
  // Tetrahedra from a reference point inside the bounding box keep the sums well conditioned.
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < xyz.size() / 3; ++k) o += node(xyz, static_cast<std::int32_t>(k));
  o /= static_cast<double>(xyz.size() / 3);
  double vol = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // int (x - o)(x - o)^T dV
  for (std::size_t t = 0; t < nt; ++t) {
    Eigen::Vector3d a = node(xyz, tri[3 * t]) - o, b = node(xyz, tri[3 * t + 1]) - o,
                    c = node(xyz, tri[3 * t + 2]) - o;
    m.area += 0.5 * (b - a).cross(c - a).norm();
    double v = a.dot(b.cross(c)) / 6.0;  // signed volume of tetrahedron (o, a, b, c)
    vol += v;
    first += v * (a + b + c) / 4.0;
    // Second moment of a tetrahedron with one vertex at the origin:
    // int x x^T dV = v/20 (a a^T + b b^T + c c^T + s s^T), s = a + b + c.
    Eigen::Vector3d s = a + b + c;
    second +=
        v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(vol > 0))
    throw std::invalid_argument(
        "measure_surface: the surface encloses no positive volume (inward-facing or open)");
  m.volume = vol;
  Eigen::Vector3d cbar = first / vol;  // centroid relative to o
  m.centroid = o + cbar;
  m.second_moment = second - vol * cbar * cbar.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.second_moment);
  Eigen::Vector3d l = eig.eigenvalues();  // ascending
  for (int k = 0; k < 3; ++k) m.semi_axes[k] = std::sqrt(std::max(0.0, 5.0 * l[2 - k] / vol));
  return m;
}

TaylorDeformation taylor_deformation(const SurfaceMeasures& m, int flow, int grad) {
  Eigen::Matrix2d j;
  j << m.second_moment(flow, flow), m.second_moment(flow, grad), m.second_moment(grad, flow),
      m.second_moment(grad, grad);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(j);
  TaylorDeformation d;
  // The 2-D block of an ellipsoid with one axis normal to the plane is (V/5) diag(L^2, B^2).
  d.L = std::sqrt(std::max(0.0, 5.0 * eig.eigenvalues()[1] / m.volume));
  d.B = std::sqrt(std::max(0.0, 5.0 * eig.eigenvalues()[0] / m.volume));
  d.D = (d.L + d.B) > 0 ? (d.L - d.B) / (d.L + d.B) : 0.0;
  Eigen::Vector2d major = eig.eigenvectors().col(1);
  if (major[0] < 0) major = -major;
  d.inclination_rad = std::atan2(major[1], major[0]);
  return d;
}

SideProfile side_profile(std::span<const double> xyz, int view_axis) {
  const int u = (view_axis + 1) % 3, v = (view_axis + 2) % 3;
  if (xyz.size() < 6) return {};
  std::vector<Eigen::Vector2d> s(xyz.size() / 3);
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = {xyz[3 * i + u], xyz[3 * i + v]};
  // The outline: the convex hull of the projected nodes (Andrew's monotone chain).
  std::sort(s.begin(), s.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto turn = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * s.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {  // lower chain
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], s[i]) <= 0) --k;
    hull[k++] = s[i];
  }
  for (std::size_t i = s.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
    while (k >= lower && turn(hull[k - 2], hull[k - 1], s[i]) <= 0) --k;
    hull[k++] = s[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  // The outline's area and moments sxx = int x^2, syy = int y^2, sxy = int x y (counter-clockwise
  // polygon, about its first corner for round-off), then about its centroid.
  double A = 0, cx = 0, cy = 0, sxx = 0, syy = 0, sxy = 0;
  const Eigen::Vector2d o = hull.front();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d p0 = hull[i] - o, p1 = hull[(i + 1) % hull.size()] - o;
    const double c = p0.x() * p1.y() - p1.x() * p0.y();
    A += 0.5 * c;
    cx += (p0.x() + p1.x()) * c / 6.0;
    cy += (p0.y() + p1.y()) * c / 6.0;
    sxx += (p0.x() * p0.x() + p0.x() * p1.x() + p1.x() * p1.x()) * c / 12.0;
    syy += (p0.y() * p0.y() + p0.y() * p1.y() + p1.y() * p1.y()) * c / 12.0;
    sxy += (2.0 * p0.x() * p0.y() + p0.x() * p1.y() + p1.x() * p0.y() + 2.0 * p1.x() * p1.y()) * c /
           24.0;
  }
  SideProfile out;
  if (!(A > 0)) return out;
  cx /= A;
  cy /= A;
  Eigen::Matrix2d J;
  J << sxx - A * cx * cx, sxy - A * cx * cy, sxy - A * cx * cy, syy - A * cy * cy;
  // A filled ellipse of semi-axes a >= b has J = (A / 4) diag(a^2, b^2) in its axes.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(J);
  out.D1 = 4.0 * std::sqrt(std::max(0.0, eig.eigenvalues()[1] / A));
  out.D2 = 4.0 * std::sqrt(std::max(0.0, eig.eigenvalues()[0] / A));
  Eigen::Vector2d major = eig.eigenvectors().col(1);
  if (major.y() < 0 || (major.y() == 0 && major.x() < 0)) major = -major;
  out.major_angle_rad = std::atan2(major.y(), major.x());
  out.area = A;
  return out;
}

Eigen::Matrix3d stresslet(std::span<const double> pts, std::span<const double> forces,
                          const Eigen::Vector3d& c, std::span<const double> xyz,
                          std::span<const std::int32_t> tri, std::span<const double> vel,
                          double mu) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k + 2 < pts.size(); k += 3) {
    Eigen::Vector3d x(pts[k] - c[0], pts[k + 1] - c[1], pts[k + 2] - c[2]);
    Eigen::Vector3d f(forces[k], forces[k + 1], forces[k + 2]);
    s += 0.5 * (x * f.transpose() + f * x.transpose());
  }
  if (!vel.empty()) {
    // -mu int (u n^T + n u^T) dA with u linear on each triangle: int u dA = A (u_a + u_b + u_c)/3.
    for (std::size_t t = 0; t < tri.size() / 3; ++t) {
      Eigen::Vector3d a = node(xyz, tri[3 * t]), b = node(xyz, tri[3 * t + 1]),
                      cc = node(xyz, tri[3 * t + 2]);
      Eigen::Vector3d n_area = 0.5 * (b - a).cross(cc - a);  // outward normal times area
      Eigen::Vector3d u =
          (node(vel, tri[3 * t]) + node(vel, tri[3 * t + 1]) + node(vel, tri[3 * t + 2])) / 3.0;
      s -= mu * (u * n_area.transpose() + n_area * u.transpose());
    }
  }
  s -= (s.trace() / 3.0) * Eigen::Matrix3d::Identity();
  return s;
}

}  // namespace lbfea::solid
