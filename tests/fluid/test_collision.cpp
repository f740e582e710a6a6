// Collision operators at one node.
#include <gtest/gtest.h>

#include "fluid_lbm/collision/collision.hpp"

using namespace lbfea::fluid;

namespace {
// A node away from equilibrium: equilibrium of (rho, u) plus a fixed perturbation.
void perturbed(double (&f)[d3q19::Q]) {
  equilibrium(f, 1.02, 0.03, -0.02, 0.01);
  for (int i = 0; i < d3q19::Q; ++i) f[i] += 1e-3 * ((i * 7) % 5 - 2) * d3q19::weight(i);
}
void mass_momentum(const double (&f)[d3q19::Q], double& m, double (&j)[3]) {
  m = 1.0;
  j[0] = j[1] = j[2] = 0.0;
  for (int i = 0; i < d3q19::Q; ++i) {
    m += f[i];
    for (int a = 0; a < 3; ++a) j[a] += d3q19::c[i][a] * f[i];
  }
}
}  // namespace

// Guards BGK and TRT without force: collision conserves mass and momentum. Round-off on O(1)
// sums of 19 terms: 1e-15.
TEST(Collision, ConservesMassAndMomentum) {
  for (int op = 0; op < 2; ++op) {
    double f[d3q19::Q];
    perturbed(f);
    double m0, j0[3], m1, j1[3];
    mass_momentum(f, m0, j0);
    const BodyForce<double> none{};
    if (op == 0) collide<double, false>(f, Bgk<double>::at(0.7, 0.1875), none);
    else collide<double, false>(f, Trt<double>::at(0.7, 0.1875), none);
    mass_momentum(f, m1, j1);
    EXPECT_NEAR(m1, m0, 1e-15) << (op ? "trt" : "bgk");
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(j1[a], j0[a], 1e-15) << (op ? "trt" : "bgk");
  }
}

// Guards Guo forcing: one collision adds exactly F to the momentum (with u = (j + F/2)/rho the
// post-collision momentum is j + F) and no mass. Round-off: 1e-15.
TEST(Collision, GuoForceAddsItsMomentum) {
  const std::array<double, 3> F = {1e-4, -2e-4, 3e-5};
  for (int op = 0; op < 2; ++op) {
    double f[d3q19::Q];
    perturbed(f);
    double m0, j0[3], m1, j1[3];
    mass_momentum(f, m0, j0);
    const auto bf = BodyForce<double>::make(F);
    if (op == 0) collide<double, true>(f, Bgk<double>::at(0.9, 0.1875), bf);
    else collide<double, true>(f, Trt<double>::at(0.9, 0.1875), bf);
    mass_momentum(f, m1, j1);
    EXPECT_NEAR(m1, m0, 1e-15);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(j1[a], j0[a] + F[size_t(a)], 1e-15);
  }
}

// Guards that TRT with Lambda = (tau - 1/2)^2 is BGK (omega- = omega+). Round-off: 1e-16 on
// deviations of order 1e-2.
TEST(Collision, TrtWithBgkLambdaIsBgk) {
  const double tau = 0.83;
  double a[d3q19::Q], b[d3q19::Q];
  perturbed(a);
  perturbed(b);
  const BodyForce<double> none{};
  collide<double, false>(a, Bgk<double>::at(tau, 0.0), none);
  collide<double, false>(b, Trt<double>::at(tau, (tau - 0.5) * (tau - 0.5)), none);
  for (int i = 0; i < d3q19::Q; ++i) EXPECT_NEAR(a[i], b[i], 1e-16) << i;
}

// Guards the equilibrium: it is a fixed point of the collision (no force).
TEST(Collision, EquilibriumIsAFixedPoint) {
  double f[d3q19::Q], g[d3q19::Q];
  equilibrium(f, 0.98, 0.02, 0.01, -0.03);
  std::copy(std::begin(f), std::end(f), std::begin(g));
  collide<double, false>(g, Trt<double>::at(0.6, 0.1875), BodyForce<double>{});
  for (int i = 0; i < d3q19::Q; ++i) EXPECT_NEAR(g[i], f[i], 1e-16) << i;  // round-off
}
