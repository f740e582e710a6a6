// Corotated shell elements (solid_fea/assembly/corotation.hpp) on the Evans-Fung red-cell mesh
// (D = 16, l_FEA = 2, the CI suspension's cell).
//
// What must hold, and why the bounds are what they are:
//  * a rigid turn of any size costs no energy and no force: u_d and theta_d are exactly zero
//    then, so only round-off is left (relative 1e-20 on energy against a 1 % stretch's energy,
//    whose u_d is 1e-2 of the size where round-off is 1e-16: (1e-14)^2 / (1e-2)^2 ~ 1e-24, 1e4
//    of margin). The linear shell's energy of the same turn is of order theta^4 (the turn's
//    stretch 1 - cos theta squared), the defect the option removes: the test checks it is large;
//  * turning a deformed state rigidly turns its forces and keeps its energy (objectivity): both
//    hold in exact arithmetic, so 1e-12 relative is round-off with margin;
//  * a uniform stretch has no rotation: f_corot = K x to round-off (1e-12 relative), and its
//    element strain (the guard's measure) is the stretch;
//  * small displacements of size eps give the linear shell: f_corot - K x is second order in eps,
//    so halving eps halves |f_corot - K x| / |K x| (measured ratio 2 within 10 %);
//  * the force is the energy's gradient (central differences), with moments on the additive
//    rotation vectors through the left Jacobian, itself checked against exp;
//  * a curled cell released keeps its energy within the bounds stated at the test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "solid_fea/assembly/corotation.hpp"
#include "solid_fea/assembly/model.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/modal/modal.hpp"
#include "solid_fea/particle/particle_system.hpp"

using namespace lbfea::solid;

namespace {

struct Cell {
  FeModel model;
  SparseMatrix K;
  Cell() {
    ShellSection s;
    s.material = {1.0, 0.48, 1.0};
    s.thickness = 0.3;
    model = FeModel::shell_model(rbc_surface(16.0, 2.0), s);
    K = assemble_stiffness(model);
  }
  long dofs() const { return model.dofs(); }
};

Eigen::Matrix3d turn(double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized())
      .toRotationMatrix();
}

/// Displacements of the rigid turn Q about the origin: (Q - I) X, nodal rotations log Q.
Eigen::VectorXd rigid_turn(const Cell& c, const Eigen::Matrix3d& Q) {
  Eigen::VectorXd x(c.dofs());
  const Eigen::AngleAxisd aa(Q);
  for (std::size_t i = 0; i < c.model.nodes.size(); ++i) {
    x.segment<3>(6 * i) = (Q - Eigen::Matrix3d::Identity()) * c.model.nodes[i];
    x.segment<3>(6 * i + 3) = aa.angle() * aa.axis();
  }
  return x;
}

Eigen::VectorXd random_field(const Cell& c, double size, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd x(c.dofs());
  for (long r = 0; r < x.size(); ++r) x(r) = size * u(gen);
  return x;
}

Eigen::VectorXd stretch(const Cell& c, double e) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(c.dofs());
  for (std::size_t i = 0; i < c.model.nodes.size(); ++i) x.segment<3>(6 * i) = e * c.model.nodes[i];
  return x;
}

double linear_energy(const Cell& c, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(c.K * x);
}

}  // namespace

TEST(Corotation, ARigidTurnOfAnySizeCostsNoEnergyAndNoForce) {
  const Cell c;
  const CorotatedShells co(c.model);
  const Eigen::VectorXd s = stretch(c, 0.01);
  const double U_ref = co.energy(s.data(), 1);
  const double f_ref = (c.K * s).norm();
  ASSERT_GT(U_ref, 0);
  for (double deg : {5.0, 45.0, 90.0, 170.0}) {
    const Eigen::VectorXd x = rigid_turn(c, turn(deg));
    EXPECT_LT(co.energy(x.data(), 1), 1e-20 * U_ref) << deg << " degrees";
    EXPECT_LT(co.internal_force(x.data(), 1).norm(), 1e-10 * f_ref) << deg << " degrees";
    EXPECT_LT(co.max_strain(x.data(), 1), 1e-12) << deg << " degrees";
    // The linear shell's energy of the same turn: (1 - cos theta)^2-sized, e.g. 45 degrees is a
    // 29 % "strain", far above the 1 % stretch.
    if (deg >= 45) {
      EXPECT_GT(linear_energy(c, x), U_ref) << deg << " degrees";
    }
  }
}

TEST(Corotation, TurningADeformedStateTurnsItsForcesAndKeepsItsEnergy) {
  const Cell c;
  const CorotatedShells co(c.model);
  const Eigen::VectorXd x0 = stretch(c, 0.01) + random_field(c, 0.02, 7);
  const Eigen::VectorXd f0 = co.internal_force(x0.data(), 1);
  const double U0 = co.energy(x0.data(), 1);
  for (double deg : {30.0, 120.0}) {
    const Eigen::Matrix3d Q = turn(deg);
    Eigen::VectorXd x(c.dofs()), f_expected(c.dofs());
    for (std::size_t i = 0; i < c.model.nodes.size(); ++i) {
      const Vec3 X = c.model.nodes[i];
      const Vec3 th = x0.segment<3>(6 * i + 3);
      const double a = th.norm();
      const Eigen::Matrix3d Ri =
          a > 0 ? Eigen::AngleAxisd(a, th / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
      const Eigen::AngleAxisd turned(Q * Ri);
      x.segment<3>(6 * i) = Q * (X + x0.segment<3>(6 * i)) - X;
      x.segment<3>(6 * i + 3) = turned.angle() * turned.axis();
      f_expected.segment<3>(6 * i) = Q * f0.segment<3>(6 * i);
      // Moments on the rotation vectors turn as spatial moments, J(theta)^-T m.
      f_expected.segment<3>(6 * i + 3) = left_jacobian(x.segment<3>(6 * i + 3)).transpose() * Q *
                                         inverse_left_jacobian(th).transpose() *
                                         f0.segment<3>(6 * i + 3);
    }
    EXPECT_NEAR(co.energy(x.data(), 1), U0, 1e-12 * U0) << deg << " degrees";
    EXPECT_LT((co.internal_force(x.data(), 1) - f_expected).norm(), 1e-12 * f0.norm())
        << deg << " degrees";
  }
}

TEST(Corotation, AUniformStretchIsTheLinearShells) {
  const Cell c;
  const CorotatedShells co(c.model);
  const Eigen::VectorXd x = stretch(c, 0.02);
  const Eigen::VectorXd Kx = c.K * x;
  EXPECT_LT((co.internal_force(x.data(), 1) - Kx).norm(), 1e-12 * Kx.norm());
  EXPECT_NEAR(co.energy(x.data(), 1), linear_energy(c, x), 1e-12 * linear_energy(c, x));
  // The guard's strain (solid.max_strain) of a uniform stretch e is e.
  EXPECT_NEAR(co.max_strain(x.data(), 1), 0.02, 1e-12);
}

TEST(Corotation, SmallDisplacementsGiveTheLinearShellToSecondOrder) {
  const Cell c;
  const CorotatedShells co(c.model);
  double previous = 0;
  for (double eps : {4e-3, 2e-3, 1e-3}) {
    const Eigen::VectorXd x = random_field(c, eps, 11);
    const Eigen::VectorXd Kx = c.K * x;
    const double rel = (co.internal_force(x.data(), 1) - Kx).norm() / Kx.norm();
    EXPECT_LT(rel, 10 * eps) << "eps " << eps;
    if (previous > 0) {
      EXPECT_NEAR(previous / rel, 2.0, 0.2) << "eps " << eps;
    }
    previous = rel;
    // The correction the particle system adds to the load: -(f_corot - K x).
    Eigen::VectorXd load = Eigen::VectorXd::Zero(c.dofs());
    co.add_correction(x.data(), 1, load.data(), 1);
    EXPECT_LT((load + co.internal_force(x.data(), 1) - Kx).norm(), 1e-12 * Kx.norm());
  }
}

namespace {

/// The cell curled about the y axis onto a cylinder of radius R / alpha (its mid-plane bent
/// nearly isometrically): triangles near the rim turn by up to alpha against the body frame.
Eigen::VectorXd curl(const FeModel& m, double alpha) {
  const double R = 8.0, rho = R / alpha;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.dofs());
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const Vec3 X = m.nodes[i];
    const double s = X.x() / rho;
    x.segment<3>(6 * i) =
        Vec3((rho - X.z()) * std::sin(s), X.y(), rho - (rho - X.z()) * std::cos(s)) - X;
    x(6 * i + 4) = -s;
  }
  return x;
}

/// A corotated cell of section s curled by alpha and released (lumped mass, average acceleration,
/// no damping or load) for `steps` steps of dt: the worst |E - E0| / E0 of strain plus kinetic
/// energy in each half of the run (NaN once not finite), and the smallest strain energy over E0.
struct Release {
  double worst[2] = {0, 0};
  double smallest_strain = 1;
};
Release release(const ShellSection& s, double alpha, double dt, int steps, int passes = 0) {
  const SurfaceMesh mesh = rbc_surface(16.0, 2.0);
  FeTypeOptions opt;
  opt.newmark.dt = dt;
  opt.corotational = true;
  opt.corotation_passes = passes;
  auto type =
      std::make_shared<FeParticleType>("rbc", FeModel::shell_model(mesh, s), mesh.triangles, opt);
  ParticleSystem sys;
  sys.add_type(type);
  sys.add_particle(0, {});
  const Eigen::VectorXd x0 = curl(type->model(), alpha);
  sys.set_body_state(0, x0, Eigen::VectorXd::Zero(x0.size()));
  const double E0 = sys.strain_energy(0);
  Release r;
  for (int n = 0; n < steps; ++n) {
    sys.step({});
    const double E = sys.strain_energy(0) + sys.kinetic_energy(0);
    double& w = r.worst[2 * n / steps];
    if (!std::isfinite(E)) {
      r.worst[0] = r.worst[1] = std::numeric_limits<double>::quiet_NaN();
      return r;
    }
    w = std::max(w, std::abs(E - E0) / E0);
    r.smallest_strain = std::min(r.smallest_strain, sys.strain_energy(0) / E0);
  }
  return r;
}

}  // namespace

TEST(Corotation, ACurledCellReleasedKeepsItsEnergy) {
  // The CI suspension's membrane (rbc_suspension_small.toml: G_s 0.036, E_B 0.0058, rho 6,
  // dt 1), curled and released without damping or load: strain and kinetic energy trade places
  // and their sum must stay. The linear shell keeps it to 5e-7 (its Newmark step conserves the
  // quadratic energy exactly); the corotated step is the trapezoidal rule on a nonlinear force,
  // which conserves it only to O(h^2 omega^2) per mode, bounded but not zero. Worst
  // |E - E0| / E0 for alpha 0.1 / 0.5 (rim turned 6 / 29 degrees) over 3000 steps, the first and
  // second half for the first row (earlier versions of this code, or
  // FeTypeOptions::corotation_passes set, for the others):
  //   consistent force (this code), at the predictor: 6.0e-5, 4.0e-5 / 3.6 %, 4.0 %
  //   the same, 1 or 2 passes more:                    6.2e-5 / 3.2-3.3 %
  //   force R K u_d without the Jacobians and spin:    0.76 % / 15 %
  //   correction one step late (no predictor):         3.9 % / 22 %
  // The bounds (1e-3, 8 %) sit between the first rows and the others. At alpha 0.5 the motion is
  // sensitive to its start: rbc_surface's mesh differs in its fifth digit between the Release
  // and the sanitizer build (its generator iterates), and the error there is 0.11 % then 0.21 %
  // against 3.6 % and 4.0 % here; under the bound either way. At alpha 0.1 it is not (5.9e-5,
  // 4.1e-5 in the sanitizer build), and there growth is checked: the second half's worst error
  // stays within 1.5 x the first half's plus 1e-4 (a bounded oscillation; the late correction's
  // negative damping grows it several-fold).
  // This membrane's dt is 0.058 T_min; a shell past the paper's dt < 0.1 T_min is test
  // AStiffShellNeedsThePapersTimeStep's. (More passes matter there: over 3000 steps at dt 1 the
  // stiff shell's error is 7 % / a blow-up at 0 passes, 2 % / 10 % with the fixed point
  // converged, 4 and 8 passes agreeing.)
  const ShellSection s = from_membrane(0.036, 0.0058, 0.48, 6.0);
  for (const auto& [alpha, bound] : {std::pair{0.1, 1e-3}, std::pair{0.5, 0.08}}) {
    const Release r = release(s, alpha, 1.0, 3000);
    // The cell did move: most of its strain energy went into motion at some point.
    EXPECT_LT(r.smallest_strain, 0.5) << "alpha " << alpha;
    EXPECT_LT(std::max(r.worst[0], r.worst[1]), bound) << "alpha " << alpha;
    if (alpha < 0.2) {
      EXPECT_LT(r.worst[1], 1.5 * r.worst[0] + 1e-4) << "alpha " << alpha;
    }
  }
  // One further pass (re-solve at the first solve's end): the same bound at alpha 0.1.
  const Release again = release(s, 0.1, 1.0, 3000, 1);
  EXPECT_LT(std::max(again.worst[0], again.worst[1]), 1e-3);
}

TEST(Corotation, TheLeftJacobianMapsAdditiveToSpatialTurns) {
  // exp(theta + d) exp(theta)^T = exp(J d) + O(d^2): with |d| = 1e-6 the remainder is ~1e-12, and
  // J^-1 J = I to round-off. Angles from the series' range (1e-4) to 3 rad.
  for (double a : {1e-4, 0.3, 1.5, 3.0}) {
    const Vec3 theta = a * Vec3(1, -2, 2).normalized(), d = 1e-6 * Vec3(0.3, 0.5, -0.8);
    const Eigen::Matrix3d turn_ =
        Eigen::AngleAxisd((theta + d).norm(), (theta + d).normalized()).toRotationMatrix() *
        Eigen::AngleAxisd(a, theta.normalized()).toRotationMatrix().transpose();
    const Eigen::AngleAxisd aa(turn_);
    EXPECT_LT((aa.angle() * aa.axis() - left_jacobian(theta) * d).norm(), 1e-11) << a;
    EXPECT_LT(
        (inverse_left_jacobian(theta) * left_jacobian(theta) - Eigen::Matrix3d::Identity()).norm(),
        1e-12)
        << a;
  }
}

TEST(Corotation, TheForceIsTheEnergysGradient) {
  const Cell c;
  const CorotatedShells co(c.model);
  for (double alpha : {0.1, 0.5}) {
    Eigen::VectorXd x = curl(c.model, alpha) + random_field(c, 0.02, 5);
    const Eigen::VectorXd f = co.internal_force(x.data(), 1);
    Eigen::VectorXd g(x.size());
    const double h = 1e-6;
    for (long r = 0; r < x.size(); ++r) {
      const double keep = x(r);
      x(r) = keep + h;
      const double up = co.energy(x.data(), 1);
      x(r) = keep - h;
      const double down = co.energy(x.data(), 1);
      x(r) = keep;
      g(r) = (up - down) / (2 * h);
    }
    double ft = 0, fr = 0, gt = 0, gr = 0;
    for (long i = 0; i < x.size() / 6; ++i) {
      ft += (f.segment<3>(6 * i) - g.segment<3>(6 * i)).squaredNorm();
      gt += g.segment<3>(6 * i).squaredNorm();
      fr += (f.segment<3>(6 * i + 3) - g.segment<3>(6 * i + 3)).squaredNorm();
      gr += g.segment<3>(6 * i + 3).squaredNorm();
    }
    // Central differences with h = 1e-6 leave ~1e-9 (forces) and ~1e-7 (the smaller moments) of
    // round-off; without the Jacobians the moments were 1.6 % / 5.8 % off, without the spin term
    // the forces 5e-4 / 1.6e-3: 1e-5 tells them apart.
    EXPECT_LT(std::sqrt(ft / gt), 1e-5) << "forces, alpha " << alpha;
    EXPECT_LT(std::sqrt(fr / gr), 1e-5) << "moments, alpha " << alpha;
  }
}

TEST(Corotation, AStiffShellNeedsThePapersTimeStep) {
  // The stiff shell of the other tests (E 1, t 0.3, rho 1) curled by alpha 0.1 and released,
  // 500 time units at dt 1, 0.5 and 0.25. Its T_min is 2.73 (omega_max 2.30 by power iteration):
  // dt 1 is 0.37 T_min, past the paper's dt < 0.1 T_min (2.2), which the linear shell may ignore
  // (its Newmark step is unconditionally stable and conserves energy at any dt) but the corotated
  // force, nonlinear, may not. Measured worst |E - E0| / E0: 3.4 % at dt 1, 0.34 % at 0.5,
  // 0.043 % at 0.25 (over 1000 time units 4.3 %, 0.54 %, 0.10 %, and 2.7e-4 at dt 0.16 = 0.058
  // T_min, the suspension membrane's ratio, where its own error is 6e-5): the trapezoidal rule's
  // error on the nonlinear part, second order or better. Checked: above 1 % at dt 1, and each
  // halving of dt cuts it by 3 or more (a first-order error would halve). The suspension's membrane
  // is within the rule (ratio 0.058): the start-up advice (stability_advice.cpp) warns a
  // corotational type past 0.1.
  ShellSection stiff;
  stiff.material = {1.0, 0.48, 1.0};
  stiff.thickness = 0.3;
  const ShellSection soft = from_membrane(0.036, 0.0058, 0.48, 6.0);
  const SurfaceMesh mesh = rbc_surface(16.0, 2.0);
  auto dt_over_t_min = [&](const ShellSection& s) {
    const FeModel m = FeModel::shell_model(mesh, s);
    return estimate_omega_max(assemble_stiffness(m), assemble_mass(m, MassKind::Lumped)) /
           (2 * M_PI);
  };
  EXPECT_GT(dt_over_t_min(stiff), 0.1);
  EXPECT_LT(dt_over_t_min(soft), 0.1);
  std::vector<double> worst;
  for (double dt : {1.0, 0.5, 0.25}) {
    const Release r = release(stiff, 0.1, dt, int(500 / dt));
    worst.push_back(std::max(r.worst[0], r.worst[1]));
    ASSERT_TRUE(std::isfinite(worst.back())) << "dt " << dt;
  }
  EXPECT_GT(worst[0], 0.01);
  EXPECT_GT(worst[0] / worst[1], 3.0);
  EXPECT_GT(worst[1] / worst[2], 3.0);
}

TEST(Corotation, ACopyOfTheSystemStepsAsAFreshOne) {
  // The correction at the predictor is kept across copies of the system (the near-contact
  // iteration restores the state at t and steps again), keyed by the start state: a copy that
  // steps from the same state with another load, and one that evolved differently, must give
  // what a system built afresh gives, bit for bit.
  const ShellSection s = from_membrane(0.036, 0.0058, 0.48, 6.0);
  const SurfaceMesh mesh = rbc_surface(16.0, 2.0);
  FeTypeOptions opt;
  opt.corotational = true;
  auto type =
      std::make_shared<FeParticleType>("rbc", FeModel::shell_model(mesh, s), mesh.triangles, opt);
  auto fresh = [&] {
    ParticleSystem sys;
    sys.add_type(type);
    sys.add_particle(0, {});
    const Eigen::VectorXd x0 = curl(type->model(), 0.3);
    sys.set_body_state(0, x0, Eigen::VectorXd::Zero(x0.size()));
    sys.step({});  // accelerations ready, and a cached correction for this start
    return sys;
  };
  auto load = [&](double f) {
    NodalForces n;
    n.force = Eigen::Matrix3Xd::Zero(3, long(mesh.nodes.size()));
    n.moment = Eigen::Matrix3Xd::Zero(3, long(mesh.nodes.size()));
    n.force(2, 0) = f;
    return std::vector<NodalForces>{n};
  };
  const ParticleSystem start = fresh();
  ParticleSystem a = start;
  a.step(load(1e-3));  // fills the shared cache for `start`
  ParticleSystem b = start;
  b.step(load(-2e-3));  // the same start, another load: the cached correction
  ParticleSystem b_ref = fresh();
  b_ref.step(load(-2e-3));
  EXPECT_EQ(b.body_displacement(0), b_ref.body_displacement(0));
  a.step(load(1e-3));  // evolved differently from b: evaluates its own
  ParticleSystem a_ref = fresh();
  a_ref.step(load(1e-3));
  a_ref.step(load(1e-3));
  EXPECT_EQ(a.body_displacement(0), a_ref.body_displacement(0));
  EXPECT_NE(a.body_displacement(0), b.body_displacement(0));
}
