// Per-particle surface diagnostics (volume, centroid, equivalent ellipsoid, Taylor deformation,
// stresslet of paper eq. 3.4) against closed-form values.
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "../common/icosphere.hpp"
#include "solid_fea/particle/surface_diagnostics.hpp"

using namespace lbfea::solid;

namespace {

using Mesh = ::lbfea::test::TestMesh;

Mesh icosphere(int levels) {
  return {::lbfea::test::icosphere(levels)};
}  // unit sphere, outward

Mesh cube(double a, Eigen::Vector3d o) {  // axis-aligned cube [o, o + a], 12 outward triangles
  Mesh m;
  for (int k = 0; k < 8; ++k) {
    m.xyz.push_back(o[0] + a * (k & 1));
    m.xyz.push_back(o[1] + a * ((k >> 1) & 1));
    m.xyz.push_back(o[2] + a * ((k >> 2) & 1));
  }
  m.tri = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
           2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return m;
}

}  // namespace

TEST(SurfaceMeasures, CubeIsExact) {
  // A polyhedron's volume, centroid and second moment are exact sums: round-off only.
  Mesh m = cube(2.0, {1, -3, 5});
  auto s = measure_surface(m.xyz, m.tri);
  EXPECT_NEAR(s.volume, 8.0, 1e-13);
  EXPECT_NEAR(s.area, 24.0, 1e-13);
  EXPECT_NEAR((s.centroid - Eigen::Vector3d(2, -2, 6)).norm(), 0.0, 1e-13);
  // J = V a^2 / 12 I for a cube of side a.
  EXPECT_NEAR((s.second_moment - 8.0 * 4.0 / 12.0 * Eigen::Matrix3d::Identity()).norm(), 0.0,
              1e-12);
}

TEST(SurfaceMeasures, InwardSurfaceIsRejected) {
  Mesh m = cube(1.0, {0, 0, 0});
  for (std::size_t t = 0; t < m.tri.size(); t += 3) std::swap(m.tri[t + 1], m.tri[t + 2]);
  EXPECT_THROW(measure_surface(m.xyz, m.tri), std::invalid_argument);
}

TEST(SurfaceMeasures, EllipsoidAxesAndTaylorDeformationConverge) {
  // An ellipsoid (10, 8, 6) tilted 30 degrees in the x-y plane: D = (10 - 8)/(10 + 8), angle 30
  // deg. The inscribed polyhedron's error is O(h^2): it must fall by about 4 per refinement level.
  const double a = 10, b = 8, c = 6, th = std::numbers::pi / 6;
  double prev_err = 0;
  for (int level : {3, 4, 5}) {
    Mesh m = icosphere(level);
    for (std::size_t k = 0; k < m.xyz.size(); k += 3) {
      double x = a * m.xyz[k], y = b * m.xyz[k + 1], z = c * m.xyz[k + 2];
      m.xyz[k] = 40 + std::cos(th) * x - std::sin(th) * y;
      m.xyz[k + 1] = 30 + std::sin(th) * x + std::cos(th) * y;
      m.xyz[k + 2] = 20 + z;
    }
    auto s = measure_surface(m.xyz, m.tri);
    auto d = taylor_deformation(s, 0, 1);
    double err = std::abs(d.D - 2.0 / 18.0) / (2.0 / 18.0) +
                 std::abs(s.volume / (4.0 / 3 * std::numbers::pi * a * b * c) - 1);
    EXPECT_NEAR(d.inclination_rad, th, 1e-3) << "level " << level;
    EXPECT_NEAR((s.centroid - Eigen::Vector3d(40, 30, 20)).norm(), 0.0, 1e-10);
    if (level > 3) {
      EXPECT_LT(err, prev_err / 3.0) << "not converging at second order, level " << level;
    }
    prev_err = err;
  }
  EXPECT_LT(prev_err, 2e-3);
}

TEST(SideProfile, ExactForAnEllipseAndARegularPolygon) {
  // Nodes on an ellipse of semi-axes (9, 5) turned 30 degrees in the x-y plane at 2000 angles, at
  // scattered heights, with nodes inside it (which the hull drops): the outline's equivalent
  // ellipse is the inscribed 2000-gon's, whose axes are within (pi / 2000)^2 / 2 = 1.2e-6 of the
  // ellipse's.
  const double a = 9, b = 5, th = std::numbers::pi / 6;
  std::vector<double> xyz;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> z(-3, 3), r(0, 0.9);
  auto put = [&](double x, double y) {
    for (double v : {40 + std::cos(th) * x - std::sin(th) * y,
                     30 + std::sin(th) * x + std::cos(th) * y, 20 + z(rng)})
      xyz.push_back(v);
  };
  for (int k = 0; k < 2000; ++k) {
    const double t = 2 * std::numbers::pi * k / 2000;
    put(a * std::cos(t), b * std::sin(t));
    put(r(rng) * a * std::cos(t), r(rng) * b * std::sin(t));
  }
  const SideProfile p = side_profile(xyz, 2);
  EXPECT_NEAR(p.D1 / (2 * a), 1.0, 2e-6);
  EXPECT_NEAR(p.D2 / (2 * b), 1.0, 2e-6);
  EXPECT_NEAR(p.major_angle_rad, th, 1e-9);
  EXPECT_NEAR(p.area / (std::numbers::pi * a * b), 1.0, 2e-6);
  // A box's corners seen along x: the rectangle of its y and z sides l = 6, w = 2, whose
  // J = (A / 12) diag(l^2, w^2) gives equivalent axes 2 l / sqrt(3) and 2 w / sqrt(3), along z
  // (the view's second axis: y, z in cyclic order from x).
  std::vector<double> box;
  for (int k = 0; k < 8; ++k)
    for (double v : {5.0 * (k & 1), 2.0 * ((k >> 1) & 1), 6.0 * ((k >> 2) & 1)}) box.push_back(v);
  const SideProfile side = side_profile(box, 0);
  EXPECT_NEAR(side.D1, 12 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(side.D2, 4 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(side.major_angle_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(side.area, 12.0, 1e-12);
  // A regular heptagon: its second moments are isotropic, so D1 = D2.
  std::vector<double> hept;
  for (int k = 0; k < 7; ++k)
    for (double v : {3 * std::cos(2 * std::numbers::pi * k / 7),
                     3 * std::sin(2 * std::numbers::pi * k / 7), 0.0})
      hept.push_back(v);
  const SideProfile h = side_profile(hept, 2);
  EXPECT_NEAR(h.D1, h.D2, 1e-12);
}

TEST(Stresslet, UniformPressureHasNoStresslet) {
  // f = -p n A at triangle centroids: sum x f^T = -p V I exactly (divergence theorem, centroid rule
  // exact for linear integrands), so the trace-free stresslet vanishes to round-off.
  Mesh m = icosphere(3);
  std::vector<double> pts, f;
  for (std::size_t t = 0; t < m.tri.size(); t += 3) {
    Eigen::Vector3d A(&m.xyz[3 * m.tri[t]]), B(&m.xyz[3 * m.tri[t + 1]]),
        C(&m.xyz[3 * m.tri[t + 2]]);
    Eigen::Vector3d na = 0.5 * (B - A).cross(C - A), x = (A + B + C) / 3;
    for (int d = 0; d < 3; ++d) {
      pts.push_back(x[d]);
      f.push_back(-2.5 * na[d]);
    }
  }
  auto s = measure_surface(m.xyz, m.tri);
  Eigen::Matrix3d S = stresslet(pts, f, s.centroid, m.xyz, m.tri, {}, 1.0);
  EXPECT_LT(S.norm(), 1e-13);
}

TEST(Stresslet, SurfaceVelocityTerm) {
  // For u = (W + E) x, the velocity term is -mu int (u n^T + n u^T) dA = -2 mu V E exactly
  // (u linear on flat triangles); the rotation W contributes nothing.
  Mesh m = icosphere(3);
  Eigen::Matrix3d E, W;
  E << 0, 0.5, 0, 0.5, 0, 0, 0, 0, 0;
  W << 0, 0.3, 0, -0.3, 0, 0.2, 0, -0.2, 0;
  std::vector<double> vel;
  for (std::size_t k = 0; k < m.xyz.size(); k += 3) {
    Eigen::Vector3d u = (W + E) * Eigen::Vector3d(m.xyz[k], m.xyz[k + 1], m.xyz[k + 2]);
    for (int d = 0; d < 3; ++d) vel.push_back(u[d]);
  }
  auto s = measure_surface(m.xyz, m.tri);
  Eigen::Matrix3d S = stresslet({}, {}, s.centroid, m.xyz, m.tri, vel, 0.7);
  EXPECT_LT((S + 2 * 0.7 * s.volume * E).norm(), 1e-12);
}
