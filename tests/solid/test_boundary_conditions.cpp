// Boundary-condition tests (solid_fea/assembly/boundary_conditions.hpp, constrained_newmark.hpp):
// group loads sum to the requested totals and are spread as linear shape functions integrate a
// uniform load; merged supports; the rigid motions supports leave free; the constrained Newmark
// integrator against a one-DOF closed form.
#include <gtest/gtest.h>

#include <cmath>

#include "solid_fea/assembly/boundary_conditions.hpp"
#include "solid_fea/integrate/constrained_newmark.hpp"

using namespace lbfea::solid;

namespace {

// The unit square z = 0 as two triangles (normals +z), a polyline 0-1-2 of lengths 1 and 3
// along x through extra nodes, and groups on each.
GmshMesh square() {
  GmshMesh m;
  m.nodes = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(4, 0, 0)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.lines = {{0, 1}, {1, 4}};
  m.points = {2};
  m.groups = {GmshGroup{"corner", 0, 1, {0}, {2}}, GmshGroup{"line", 1, 1, {0, 1}, {0, 1, 4}},
              GmshGroup{"face", 2, 1, {0, 1}, {0, 1, 2, 3}}};
  return m;
}

Eigen::Matrix3Xd reference(const GmshMesh& m) {
  Eigen::Matrix3Xd r(3, static_cast<long>(m.nodes.size()));
  for (std::size_t i = 0; i < m.nodes.size(); ++i) r.col(static_cast<long>(i)) = m.nodes[i];
  return r;
}

FeModel shell_of(const GmshMesh& m) {
  return FeModel::shell_model(m.surface(), ShellSection{});
}

}  // namespace

// Guards: a total force on a line group goes to its nodes by length (L/2 to each end of each
// line): lengths 1 and 3 give 1/8, 1/2, 3/8 of the total; the shares sum to it (round-off).
TEST(GroupLoads, LineForceIsSharedByLength) {
  const GmshMesh m = square();
  GroupLoads g(5);
  g.add_force(m, m.groups[1], Vec3(0, 0, 8));
  const Eigen::Matrix3Xd f = g.at(reference(m), 1.0);
  EXPECT_NEAR(f(2, 0), 1.0, 1e-14);
  EXPECT_NEAR(f(2, 1), 4.0, 1e-14);
  EXPECT_NEAR(f(2, 4), 3.0, 1e-14);
  EXPECT_NEAR(f.rowwise().sum()(2), 8.0, 1e-13);
}

// Guards: a traction on a surface gives t A / 3 per triangle corner (nodes 0 and 2 are on both
// triangles: 2 x 1/6), summing to t times the area; the load factor scales it.
TEST(GroupLoads, TractionIsIntegratedOverTheArea) {
  const GmshMesh m = square();
  GroupLoads g(5);
  g.add_traction(m, m.groups[2], Vec3(3, 0, 0));
  const Eigen::Matrix3Xd f = g.at(reference(m), 2.0);
  EXPECT_NEAR(f(0, 0), 2.0 * 3 * 2 / 6.0, 1e-14);
  EXPECT_NEAR(f(0, 1), 2.0 * 3 / 6.0, 1e-14);
  EXPECT_NEAR(f.rowwise().sum()(0), 2.0 * 3 * 1.0, 1e-13);
  EXPECT_EQ(f.col(4).norm(), 0.0);
}

// Guards: a pressure pushes along the triangles' normals of the geometry it is given (it
// follows the deformation): p A along +z on the flat square, along +x once it is turned.
TEST(GroupLoads, PressureFollowsTheGeometry) {
  const GmshMesh m = square();
  GroupLoads g(5);
  g.add_pressure(m, m.groups[2], 0.5);
  Eigen::Matrix3Xd r = reference(m);
  EXPECT_NEAR(g.at(r, 1.0).rowwise().sum()(2), 0.5, 1e-14);
  for (long i = 0; i < r.cols(); ++i) r.col(i) = Vec3(r(2, i), r(1, i), -r(0, i));  // z -> x
  const Vec3 total = g.at(r, 1.0).rowwise().sum();
  EXPECT_NEAR(total.x(), 0.5, 1e-14);
  EXPECT_NEAR(total.z(), 0.0, 1e-14);
}

// Guards: a point group shares a total equally; two supports holding one DOF at different values
// are reported as a conflict.
TEST(GroupLoads, PointForceAndSupportConflict) {
  const GmshMesh m = square();
  GroupLoads g(5);
  g.add_force(m, m.groups[0], Vec3(1, 2, 3));
  EXPECT_NEAR((g.at(reference(m), 1.0).col(2) - Vec3(1, 2, 3)).norm(), 0.0, 1e-15);
  const FeModel shell = shell_of(m);
  NodeSupport a{{0, 1}, {true, false, false, false, false, false}, {}};
  NodeSupport b{{1}, {true, false, false, false, false, false}, {0.1, 0, 0, 0, 0, 0}};
  int conflict = -2;
  Constraints c = merge_supports({a, a}, shell, &conflict);
  EXPECT_EQ(conflict, -1);
  EXPECT_EQ(c.dofs, (std::vector<int>{0, 6}));
  merge_supports({a, b}, shell, &conflict);
  EXPECT_EQ(conflict, 6);  // node 1, ux
}

// Guards: a clamped edge (all six DOFs on nodes 1, 2 of the square shell) leaves no rigid motion;
// its translations alone leave one, the rotation about the edge (axis y through x = 1); the
// 3-2-1 minimum of a solid leaves none, two pinned nodes of a tet leave the turn about their line.
TEST(Supports, FreeRigidMotions) {
  GmshMesh m = square();
  m.nodes.pop_back();  // the shell is the square (node 4 belongs to the polyline only)
  const FeModel shell = shell_of(m);
  std::vector<int> clamp, pins;
  for (int n : {1, 2})
    for (int k = 0; k < 6; ++k) {
      clamp.push_back(6 * n + k);
      if (k < 3) pins.push_back(6 * n + k);
    }
  EXPECT_TRUE(free_rigid_motions(shell, clamp).empty());
  const auto left = free_rigid_motions(shell, pins);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_NE(left[0].find("rotation about the axis"), std::string::npos) << left[0];
  EXPECT_NE(left[0].find("through (1, "), std::string::npos) << left[0];
  EXPECT_EQ(free_rigid_motions(shell, {}).size(), 6u);

  VolumeMesh v{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}, {{0, 1, 2, 3}}};
  const FeModel tet = FeModel::solid_model(v, Elastic{});
  EXPECT_TRUE(free_rigid_motions(tet, {0, 1, 2, 4, 5, 8}).empty());  // 3-2-1
  EXPECT_EQ(free_rigid_motions(tet, {0, 1, 2, 3, 4, 5}).size(), 1u);
}

// Guards: the held DOF drives the free one through K_fc. Springs k between a wall, DOF 0 and DOF
// 1 (K = [[2k, -k], [-k, k]]), unit masses; DOF 0 held at a from t = 0, DOF 1 starting at rest
// at 0 obeys x1'' + k x1 = k a: x1 = a (1 - cos w t), w = sqrt(k). Average-acceleration Newmark
// has no amplitude error and a period error of (w dt)^2 / 12 = 8e-6 at w dt = 0.01; over one
// period the phase error is 2 pi 8e-6 ~ 5e-5, so 1e-4 a.
TEST(ConstrainedNewmark, HeldDofDrivesTheFreeOne) {
  const double k = 4.0, a = 0.3, w = 2.0, dt = 0.005;
  SparseMatrix K(2, 2), M(2, 2);
  K.insert(0, 0) = 2 * k;
  K.insert(0, 1) = -k;
  K.insert(1, 0) = -k;
  K.insert(1, 1) = k;
  M.insert(0, 0) = 1;
  M.insert(1, 1) = 1;
  ConstrainedNewmark nm(K, M, Rayleigh{}, NewmarkParams{dt, 0.25, 0.5}, SolverKind::Sparse,
                        Constraints{{0}, {a}});
  ASSERT_EQ(nm.status(), SolverStatus::Ok);
  nm.start(Eigen::VectorXd::Zero(2), 1.0);
  const long steps = std::lround(2 * M_PI / w / dt);
  double worst = 0;
  for (long s = 0; s < steps; ++s) {
    nm.step(Eigen::VectorXd::Zero(2), 1.0);
    worst = std::max(worst, std::abs(nm.displacement()(1) - a * (1 - std::cos(w * nm.time()))));
    EXPECT_EQ(nm.displacement()(0), a);
  }
  EXPECT_LT(worst, 1e-4 * a);
}
