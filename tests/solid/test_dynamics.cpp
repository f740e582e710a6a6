// Time integration and particle tests: Newmark energy conservation and stability limits,
// conservation of momentum by a free particle in its body frame, rigid motion without strain,
// thread-count independence, sparse versus dense solves, the rigid-particle type.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "solid_fea/assembly/model.hpp"
#include "solid_fea/integrate/newmark.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/modal/modal.hpp"
#include "solid_fea/particle/particle_system.hpp"

using namespace lbfea::solid;

namespace {

ShellSection shell() {
  ShellSection s;
  s.material = {1000.0, 0.3, 1.0};
  s.thickness = 0.2;
  return s;
}

Eigen::VectorXd random_vector(long n, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd v(n);
  for (long i = 0; i < n; ++i) v(i) = u(g);
  return v;
}

struct Sdof {
  SparseMatrix K, M;
};

// Runs the Newmark stepper alone (no body frame) from displacement x0 and returns the energies.
std::vector<double> energies(const SparseMatrix& K, const SparseMatrix& M, NewmarkParams p,
                             const Eigen::VectorXd& x0, long steps) {
  NewmarkStepper st(K, M, {}, p);
  StateBlocks s;
  s.resize(K.rows(), 1);
  s.x.col(0) = x0;
  RowBlock F = RowBlock::Zero(K.rows(), 1);
  st.initial_acceleration(F, s, 0, 1);
  NewmarkWorkspace w;
  std::vector<double> e;
  for (long k = 0; k <= steps; ++k) {
    Eigen::VectorXd x = s.x.col(0), v = s.v.col(0);
    e.push_back(0.5 * x.dot(K * x) + 0.5 * v.dot(M * v));
    if (k < steps) st.step(F, s, 0, 1, w);
  }
  return e;
}

/// The shell sphere of the particle tests: R = 5, l_FEA 2.5, dt 0.05.
std::shared_ptr<FeParticleType> sphere_shell_type() {
  SurfaceMesh m = sphere_surface(5.0, 2.5);
  FeTypeOptions opt;
  opt.newmark.dt = 0.05;
  return std::make_shared<FeParticleType>("s", FeModel::shell_model(m, shell()), m.triangles, opt);
}

}  // namespace

// Guards: undamped average-acceleration Newmark (beta = 1/4, gamma = 1/2) conserves
// x'Kx/2 + v'Mv/2 exactly; over 10^4 steps only round-off accumulates (tolerance 1e-8, the
// issue's target; the random walk of 1e4 solves at 1e-16 each is far below it).
TEST(Newmark, AverageAccelerationConservesEnergy) {
  SurfaceMesh m = sphere_surface(5.0, 3.0);
  FeModel model = FeModel::shell_model(m, shell());
  SparseMatrix K = assemble_stiffness(model), M = assemble_mass(model, MassKind::Lumped);
  const double wmax = modal_analysis(K, M, false).omega_max;
  auto e = energies(K, M, {0.3 * 2 * M_PI / wmax, 0.25, 0.5}, 1e-3 * random_vector(model.dofs(), 1),
                    10000);
  double worst = 0;
  for (double v : e) worst = std::max(worst, std::abs(v - e[0]) / e[0]);
  EXPECT_LT(worst, 1e-8);
}

// Guards: linear-acceleration Newmark (beta = 1/6) is only conditionally stable: started in the
// highest mode it stays bounded at dt/T_min = 0.54 and grows at 0.56 (limit sqrt(3)/pi = 0.5513).
// Bounds: below the limit the energy of one mode only oscillates (factor < 2 allowed for the
// period-mismatch of kinetic and strain parts); above it the amplification per step is 1.23, so
// 200 steps multiply the energy by ~1e35; we ask for 1e6.
TEST(Newmark, LinearAccelerationStabilityLimit) {
  VolumeMesh v = sphere_volume(2.0, 1.5);
  FeModel model = FeModel::solid_model(v, {1000.0, 0.3, 1.0});
  SparseMatrix K = assemble_stiffness(model), M = assemble_mass(model, MassKind::Lumped);
  ModalResult r = modal_analysis(K, M, true);
  const double t_min = r.t_min();
  Eigen::VectorXd top = r.modes.col(r.modes.cols() - 1) * 1e-3;
  EXPECT_NEAR(newmark_stability_limit(1.0 / 6, 0.5, r.omega_max) / t_min, std::sqrt(3.0) / M_PI,
              1e-12);
  auto below = energies(K, M, {0.54 * t_min, 1.0 / 6, 0.5}, top, 2000);
  auto above = energies(K, M, {0.56 * t_min, 1.0 / 6, 0.5}, top, 200);
  double worst_below = 0;
  for (double e : below) worst_below = std::max(worst_below, e / below[0]);
  EXPECT_LT(worst_below, 2.0);
  EXPECT_GT(above.back() / above[0], 1e6);
}

// Guards: a free particle under no load keeps its linear momentum (exact: rigid translation is in
// K's null space; round-off 1e-12) and its angular momentum (to second order in the deformation:
// the spin's centrifugal strain, relative size rho w^2 R^2 / E ~ 1e-6 here; we allow 1e-5), and its
// centre moves at the initial velocity.
TEST(Particle, FreeParticleKeepsMomentum) {
  auto type = sphere_shell_type();
  ParticleSystem sys(1);
  int t = sys.add_type(type);
  const Vec3 V(0.01, 0.02, -0.005), W(0.03, 0.01, 0.02);
  sys.add_particle(t, {Vec3(1, 2, 3), Vec3(0.1, 0.2, 0.3), V, W});
  const Vec3 P0 = sys.linear_momentum(0), L0 = sys.angular_momentum(0);
  for (int k = 0; k < 2000; ++k) sys.step({});
  EXPECT_LT((sys.linear_momentum(0) - P0).norm() / P0.norm(), 1e-12);
  EXPECT_LT((sys.angular_momentum(0) - L0).norm() / L0.norm(), 1e-5);
  EXPECT_LT((sys.pose(0).centre - (Vec3(1, 2, 3) + V * sys.time())).norm(), 1e-9);
}

// Guards: rigid motion of any size stays out of the strain. A spinning elastic shell is stretched
// only by its centrifugal load, strain ~ rho w^2 R^2 / E, so its strain energy must scale as w^4
// (halving w divides it by 16; accepted 12..21 for the sampling of the oscillation about the
// stretched state) and stay below 4 rho w^2 R^2 / E times the spin's kinetic energy (released
// unstretched, the shell overshoots to twice the equilibrium strain: energy x4). A frame that let
// the rotation leak into x would give strain of order the kinetic energy, growing with the angle.
TEST(Particle, SpinningParticleHasOnlyCentrifugalStrain) {
  auto type = sphere_shell_type();
  const Eigen::Matrix3d J = type->frame_fit().J;
  auto worst_strain = [&](double w) {
    ParticleSystem sys(1);
    sys.add_particle(sys.add_type(type),
                     {Vec3::Zero(), Vec3::Zero(), Vec3(0.1, 0, 0), Vec3(0, 0, w)});
    double worst = 0;
    const long steps = static_cast<long>(std::lround(4.5 * M_PI / (w * sys.dt())));  // 2.25 turns
    for (long k = 0; k < steps; ++k) {
      sys.step({});
      worst = std::max(worst, sys.strain_energy(0));
    }
    // It turned with the body: the frame's angle is w t modulo 2 pi, up to the physical slowing
    // of the spin by the centrifugal stretch (inertia up by at most 4 eps: angle x (1 - 4 eps)).
    const double total = w * steps * sys.dt(), eps_w = w * w * 25.0 / 1000.0;
    Eigen::AngleAxisd turned(sys.pose(0).rotation);
    EXPECT_NEAR(turned.angle(), std::remainder(total, 2 * M_PI), 4 * eps_w * total + 1e-9);
    return worst;
  };
  const double w = 0.05, R = 5.0, eps = 1.0 * w * w * R * R / 1000.0;
  const double spin_energy = 0.5 * w * w * J(2, 2);
  const double a = worst_strain(w), b = worst_strain(w / 2);
  EXPECT_LT(a / spin_energy, 4 * eps);
  EXPECT_GT(a / b, 12.0);
  EXPECT_LT(a / b, 21.0);
}

// Guards: particles of one type solved as a block on 1 or 2 threads give bit-identical results
// (static column ranges, no reductions across particles, and both solve kernels subtract in the
// same order: 5 and 10 particles split into tile-kernel halves, 20 into row-kernel halves).
TEST(Particle, ResultsIndependentOfThreadCount) {
  SurfaceMesh m = sphere_surface(4.0, 2.5);
  FeTypeOptions opt;
  opt.newmark.dt = 0.05;
  auto type =
      std::make_shared<FeParticleType>("s", FeModel::shell_model(m, shell()), m.triangles, opt);
  auto run = [&](int threads, int P) {
    ParticleSystem sys(threads);
    int t = sys.add_type(type);
    for (int p = 0; p < P; ++p)
      sys.add_particle(
          t, {Vec3(10.0 * p, 0, 0), Vec3(0.1 * p, 0, 0), Vec3::Zero(), Vec3(0, 0.01 * p, 0)});
    std::vector<NodalForces> f(P);
    for (int p = 0; p < P; ++p) {
      Eigen::VectorXd r = random_vector(3 * static_cast<long>(m.nodes.size()), 10 + p) * 0.01;
      f[p].force = Eigen::Map<Eigen::Matrix3Xd>(r.data(), 3, static_cast<long>(m.nodes.size()));
    }
    for (int k = 0; k < 20; ++k) sys.step(f);
    std::vector<Eigen::Matrix3Xd> x;
    for (int p = 0; p < P; ++p) x.push_back(sys.positions(p));
    return x;
  };
  for (int P : {5, 10, 20}) {
    auto a = run(1, P), b = run(2, P);
    for (int p = 0; p < P; ++p)
      EXPECT_TRUE((a[p].array() == b[p].array()).all()) << P << " particles, particle " << p;
  }
}

// Guards: the CHOLMOD sparse factor and the dense inverse give the same Newmark step
// (both exact solves; the difference is round-off amplified by cond(K') ~ 1e4: tolerance 1e-10).
TEST(Newmark, SparseAndDenseSolvesAgree) {
  SurfaceMesh m = sphere_surface(4.0, 2.5);
  FeModel model = FeModel::shell_model(m, shell());
  SparseMatrix K = assemble_stiffness(model), M = assemble_mass(model, MassKind::Consistent);
  NewmarkParams p{0.05, 0.25, 0.5};
  Rayleigh d = Rayleigh::from_ratios(0.01, 1.0, 0.02, 10.0);
  NewmarkStepper sparse(K, M, d, p, SolverKind::Sparse), dense(K, M, d, p, SolverKind::Dense);
  StateBlocks a, b;
  a.resize(K.rows(), 3);
  RowBlock F(K.rows(), 3);
  for (int c = 0; c < 3; ++c) F.col(c) = random_vector(K.rows(), 20 + c);
  b = a;
  NewmarkWorkspace w;
  for (int k = 0; k < 5; ++k) {
    sparse.step(F, a, 0, 3, w);
    dense.step(F, b, 0, 3, w);
  }
  EXPECT_LT((a.x - b.x).norm() / a.x.norm(), 1e-10);
}

// Guards: Rayleigh coefficients reproduce the two target damping ratios (algebra: round-off).
TEST(Damping, RayleighMatchesTwoRatios) {
  Rayleigh r = Rayleigh::from_ratios(0.02, 0.5, 0.05, 20.0);
  EXPECT_NEAR(r.ratio(0.5), 0.02, 1e-14);
  EXPECT_NEAR(r.ratio(20.0), 0.05, 1e-14);
}

// Guards: the rigid-particle type conserves linear and angular momentum of a free, tumbling,
// asymmetric body exactly (momentum is the integrated state: round-off) and keeps its shape.
TEST(Rigid, FreeBodyConservesMomentum) {
  RigidParticleType rb =
      RigidParticleType::solid_of("e", ellipsoid_surface(Vec3(3, 2, 1), 0.3), 1.0);
  // Inscribed faceted surface at h/c = 0.3: volume a few % low.
  EXPECT_NEAR(rb.mass, 4.0 / 3 * M_PI * 6, 0.05 * rb.mass);
  ParticleSystem sys(1, 0.05);
  sys.add_particle(sys.add_type(rb),
                   {Vec3::Zero(), Vec3::Zero(), Vec3(0.1, 0, 0), Vec3(0.1, 0.3, 0.2)});
  const Vec3 L0 = sys.angular_momentum(0);
  Eigen::Matrix3Xd x0 = sys.positions(0);
  for (int k = 0; k < 1000; ++k) sys.step({});
  EXPECT_LT((sys.angular_momentum(0) - L0).norm() / L0.norm(), 1e-12);
  Eigen::Matrix3Xd x1 = sys.positions(0);
  EXPECT_NEAR((x1.col(0) - x1.col(5)).norm(), (x0.col(0) - x0.col(5)).norm(), 1e-12);
}

// Guards held_in_place (Fig. 11's configuration that is not advected): under a steady force and
// torque the body's velocity and spin grow as a free body's would (h n F / m, exactly, the
// symplectic Euler of step_rigid), while its nodes do not move at all.
TEST(Rigid, HeldBodyKeepsItsPlaceWhileItsMomentaFollowTheLoads) {
  RigidParticleType rb =
      RigidParticleType::solid_of("s", ellipsoid_surface(Vec3(2, 2, 2), 0.5), 1.0);
  rb.held = true;
  const double h = 0.5;
  ParticleSystem sys(1, h);
  sys.add_particle(sys.add_type(rb), {Vec3(5, 6, 7), Vec3::Zero(), Vec3(0.01, 0, 0), Vec3::Zero()});
  const Eigen::Matrix3Xd x0 = sys.positions(0);
  // A force along y on two opposite nodes, unequal, so there is a net force and a torque.
  NodalForces f{Eigen::Matrix3Xd::Zero(3, x0.cols()), Eigen::Matrix3Xd()};
  f.force.col(0) = Vec3(0, 2e-3, 0);
  f.force.col(1) = Vec3(0, 1e-3, 1e-3);
  const Vec3 F = f.force.rowwise().sum();
  const int n = 40;
  for (int k = 0; k < n; ++k) sys.step({f});
  const Vec3 c(5, 6, 7);
  const Vec3 T = (x0.col(0) - c).cross(f.force.col(0)) + (x0.col(1) - c).cross(f.force.col(1));
  EXPECT_EQ((sys.positions(0) - x0).cwiseAbs().maxCoeff(), 0.0);
  const Vec3 p = sys.linear_momentum(0);
  EXPECT_LT((p / rb.mass - (Vec3(0.01, 0, 0) + n * h * F / rb.mass)).norm(), 1e-15);
  // Angular momentum about the (unmoved) centre: n h T, the torque spun it up in place.
  const Vec3 L = sys.angular_momentum(0) - c.cross(p);
  EXPECT_LT((L - n * h * T).norm(), 1e-12 * (n * h * T).norm());
}

// Guards the tethered body of the coupling-stability experiments (an "oscillator"): undamped, it
// keeps k s^2 / 2 + m v^2 / 2 (Newmark average acceleration conserves a linear oscillator's energy
// exactly, up to round-off) and oscillates with the discrete frequency 2 atan(omega h / 2) / h; it
// moves only along its axis; damping b makes the energy decay.
TEST(Rigid, TetheredBodyIsANewmarkOscillator) {
  SurfaceMesh plate = square_plate(2.0, 1);
  const double m = 2.0, k = 0.5, h = 0.1, v0 = 0.01;
  for (double b : {0.0, 0.2}) {
    RigidParticleType r;
    r.name = "plate";
    r.surface = plate;
    r.mass = m;
    r.tether = Tether{Vec3::UnitZ(), k, b, 0.25, 0.5};
    ParticleSystem sys(1, h);
    const int t = sys.add_type(r);
    sys.add_particle(t, {Vec3(1, 2, 3), Vec3::Zero(), Vec3(0.3, 0.0, v0), Vec3(0.1, 0, 0)});
    const double e0 = 0.5 * m * v0 * v0;
    double last_cross = -1, first_cross = -1;
    int crossings = 0;
    double prev = 0;
    for (int n = 1; n <= 2000; ++n) {
      sys.step({});
      const Pose p = sys.pose(0);
      EXPECT_DOUBLE_EQ(p.centre.x(), 1.0);  // only the axial part of the initial velocity counts
      EXPECT_DOUBLE_EQ(p.centre.y(), 2.0);
      const double s = p.centre.z() - 3.0, e = sys.strain_energy(0) + sys.kinetic_energy(0);
      if (b == 0.0) {
        EXPECT_NEAR(e, e0, 1e-14);
      }
      if (n > 1 && (prev > 0) != (s > 0)) {
        const double tc = (n - 1 + prev / (prev - s)) * h;
        if (first_cross < 0) first_cross = tc;
        last_cross = tc;
        ++crossings;
      }
      prev = s;
    }
    if (b == 0.0) {
      // Zero crossings are half periods; linear interpolation between steps is second-order
      // accurate.
      const double period = 2.0 * (last_cross - first_cross) / (crossings - 1);
      const double omega = std::sqrt(k / m), discrete = 2.0 * std::atan(omega * h / 2.0) / h;
      EXPECT_NEAR(period, 2.0 * M_PI / discrete, 1e-3);
    } else {
      EXPECT_LT(sys.strain_energy(0) + sys.kinetic_energy(0), 1e-6 * e0);
    }
  }
}

// Guards the per-step blow-up check (ParticleSystem::check_state, used by the coupled solid's
// guard every step): it sweeps the row-major state blocks of all particles at once, so it must
// still attribute a non-finite value, and the largest displacement, to the right particle. Three
// particles of one type: a NaN velocity in the second and a displacement of 0.7 in the third's
// last DOF are found there and nowhere else; an Inf displacement reads as not finite too.
TEST(Particle, StateCheckFindsTheParticle) {
  auto type = sphere_shell_type();
  ParticleSystem sys(1);
  const int t = sys.add_type(type);
  for (int p = 0; p < 3; ++p) sys.add_particle(t, {Vec3(20.0 * p, 0, 0)});
  sys.step({});
  const long n = sys.body_displacement(0).size();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), v = Eigen::VectorXd::Zero(n);
  v[n / 2] = std::numeric_limits<double>::quiet_NaN();
  sys.set_body_state(1, x, v);
  v[n / 2] = 0.0;
  x[n - 1] = -0.7;
  sys.set_body_state(2, x, v);
  auto k = sys.check_state();
  ASSERT_EQ(k.size(), 3u);
  EXPECT_TRUE(k[0].finite);
  EXPECT_FALSE(k[1].finite);
  EXPECT_TRUE(k[2].finite);
  EXPECT_LT(k[0].max_displacement, 1e-3);
  EXPECT_EQ(k[2].max_displacement, 0.7);
  x[n - 1] = std::numeric_limits<double>::infinity();
  sys.set_body_state(0, x, v);
  k = sys.check_state();
  EXPECT_FALSE(k[0].finite);
}
