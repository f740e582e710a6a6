// Validation at CI sizes against analytic results (formulas.md), each with its convergence:
// inflated thin sphere, simply supported plate, breathing sphere (modal and transient).
#include <gtest/gtest.h>

#include <cmath>

#include "solid_fea/app/studies.hpp"

using namespace lbfea::solid;

namespace {
ShellSection thin() {
  ShellSection s;
  s.material = {1000.0, 0.3, 1.0};
  s.thickness = 0.1;  // R / t = 100: membrane theory's bending correction is O(t/R)^2 ~ 1e-4
  return s;
}
}  // namespace

// Guards: Delta R = P R^2 (1 - nu) / (2 E t) within 1 % at l_FEA = 1.5 (<= 2, the issue's
// target), and the error falls like l_FEA^2 (flat facets on a curved surface: order 2; we
// accept a fitted order in [1.6, 2.4] over l_FEA = 3, 2, 1.5).
TEST(Validation, ShellInflationConverges) {
  std::vector<double> h, e;
  for (double l : {3.0, 2.0, 1.5}) {
    StudyPoint p = shell_inflation(10.0, l, thin(), 0.01);
    h.push_back(p.l_fea);
    e.push_back(p.relative_error());
  }
  EXPECT_LT(std::abs(e.back()), 0.01);
  double order = observed_order(h, e);
  EXPECT_GT(order, 1.6);
  EXPECT_LT(order, 2.4);
}

// Guards: simply supported plate centre deflection within 2 % of Kirchhoff theory at 8 x 8
// squares and converging at order ~2 (DKT: O(h^2) in deflection; accepted [1.6, 2.6]). The
// reference coefficient 0.00406 is given to 3 digits (0.1 %), far below the 2 % tolerance.
TEST(Validation, PlateBendingConverges) {
  std::vector<double> h, e;
  for (int n : {4, 8, 16}) {
    StudyPoint p = plate_bending(20.0, n, thin(), 1e-3);
    h.push_back(p.l_fea);
    e.push_back(p.relative_error());
  }
  EXPECT_LT(std::abs(e[1]), 0.02);
  double order = observed_order(h, e);
  EXPECT_GT(order, 1.6);
  EXPECT_LT(order, 2.6);
}

// Guards: breathing period T = 2 pi R sqrt(rho (1 - nu) / (2 E)) within 2 % (the target)
// from the modal analysis and from a transient run, at l_FEA = 3 (CI size). Newmark's period
// error at 200 steps per period is (2 pi / 200)^2 / 12 ~ 1e-4, far below the tolerance.
TEST(Validation, ShellBreathingPeriod) {
  BreathingResult b = shell_breathing(10.0, 3.0, thin(), 200, 4, true);
  EXPECT_EQ(b.rigid_modes, 6);
  EXPECT_LT(std::abs(b.modal.relative_error()), 0.02);
  EXPECT_LT(std::abs(b.transient.relative_error()), 0.02);
}
