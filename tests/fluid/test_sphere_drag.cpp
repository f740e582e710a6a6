// The periodic-array drag reference (analytic/sphere_drag.hpp) against the published values it is
// built from, and the drag-factor definition a body-force-driven lattice box must use.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fluid_lbm/analytic/sphere_approach.hpp"
#include "fluid_lbm/analytic/sphere_drag.hpp"

using namespace lbfea::fluid::analytic;

namespace {
/// Half a unit in the last digit Zick & Homsy print: 4 significant figures up to phi = 0.216
/// (2.008 ... 7.442), 3 above (15.4, 28.1, 42.1).
double table_rounding(const DragPoint& p) {
  return (p.phi <= 0.216 ? 0.0005 : 0.05) / p.K;
}
}  // namespace

// Guards the reference against Zick & Homsy (1982) Table 2: at every tabulated phi the reference
// gives the printed K to the table's own rounding (the reference is built to pass through them;
// a slip in the table or the interpolation shows here).
TEST(PeriodicArrayDrag, ReferenceReproducesZickHomsyTable) {
  for (const DragPoint& p : kZickHomsySimpleCubic)
    EXPECT_NEAR(periodic_array_k(p.phi) / p.K, 1.0, table_rounding(p)) << "phi = " << p.phi;
}

// Guards the two transcriptions against each other: the Sangani & Acrivos (1982) series and Zick &
// Homsy's (1982) table are independent solutions. Where the reference uses the series (phi up to
// 0.125) they agree to the table's rounding; at 0.216 to 2e-4, the size of the series' last terms
// there (chi = 2a / L = 0.74: terms 24 .. 30 are 1e-4 .. 4e-4 of K), its truncation error. Most
// terms exceed these tolerances, so a slip in transcribing one shows. Above, the series falls
// behind (a power series in chi, slowly convergent near contact), by +0.85 % at 0.343: the
// reference follows the table there.
TEST(PeriodicArrayDrag, SanganiAcrivosSeriesAgreesWithZickHomsyWhereItConverges) {
  for (const DragPoint& p : kZickHomsySimpleCubic) {
    if (p.phi > kSeriesExactUpTo) continue;
    EXPECT_NEAR(sangani_acrivos_k(p.phi) / p.K, 1.0, table_rounding(p)) << "phi = " << p.phi;
  }
  EXPECT_NEAR(sangani_acrivos_k(0.216) / 7.442, 1.0, 2e-4);
  EXPECT_GT(sangani_acrivos_k(0.343) / 15.4 - 1.0, 0.005);
}

// Guards the hydrodynamic-radius inversion on a dense array, where a fixed-point iteration
// diverges: the reference's own K at a radius 3 % off the nominal maps back to that radius.
TEST(PeriodicArrayDrag, HydrodynamicRadiusInvertsTheReference) {
  const double L = 16.0, a = 6.0;
  for (double ah : {0.97 * a, a, 1.03 * a}) {
    const double K = periodic_array_k(sphere_fraction(ah, L, L, L)) * ah / a;
    EXPECT_NEAR(hydrodynamic_radius(K, a, L, L, L), ah, 1e-9);
  }
}

// Guards the dilute limit: K -> 1 as phi -> 0 (an isolated sphere, Stokes drag), and Hasimoto's
// leading correction 1/K = 1 - 1.7601 phi^(1/3): at phi = 1e-6 the next term (phi) is 1e-6 and
// the series agree with it to 1e-5.
TEST(PeriodicArrayDrag, DiluteLimitIsHasimoto) {
  const double phi = 1e-6;
  const double hasimoto = 1.0 / (1.0 - 1.7601 * std::cbrt(phi));
  EXPECT_NEAR(periodic_array_k(phi), hasimoto, 1e-5);
  EXPECT_NEAR(hasimoto_k(phi), hasimoto, 1e-5);
}

// Guards the short series' stated range: within 1e-4 of the long one up to phi = 0.064 (they share
// their leading terms), 0.8 % low at 0.216; so it served the shipped dilute case but not a dense
// array.
TEST(PeriodicArrayDrag, ShortSeriesIsDiluteOnly) {
  for (double phi : {0.001, 0.01, 0.027, 0.064})
    EXPECT_NEAR(hasimoto_k(phi) / sangani_acrivos_k(phi), 1.0, 1e-4) << "phi = " << phi;
  EXPECT_LT(hasimoto_k(0.216) / periodic_array_k(0.216), 0.995);
}

// Guards the interpolation between table points: K rises monotonically from 1 to close packing,
// and stays between the neighbouring table values.
TEST(PeriodicArrayDrag, ReferenceIsMonotone) {
  double last = 1.0;
  for (double phi = 0.001; phi <= kSimpleCubicMaxFraction; phi += 0.001) {
    const double k = periodic_array_k(phi);
    EXPECT_GT(k, last) << "phi = " << phi;
    last = k;
  }
}

// Guards the definition (sphere_drag.hpp): with a body force g per unit fluid volume the momentum
// exchange carries F_ME = g V_fluid at steady state, and the drag factor must be that of the
// pressure-driven array, F = G V_cell with G = g; i.e. K = g V_cell / (6 pi mu a U), not
// F_ME / (6 pi mu a U), which is low by 1 - phi. Exact arithmetic: round-off tolerance.
TEST(PeriodicArrayDrag, DragFactorUsesTheCellVolume) {
  const double g = 1e-6, L = 16.0, a = 5.0, mu = 1.0 / 6.0, U = 3e-5;
  const double V = L * L * L, phi = sphere_fraction(a, L, L, L), Vf = (1.0 - phi) * V;
  const double K = periodic_drag_factor(g * Vf, Vf, V, mu, a, U);
  EXPECT_NEAR(K / (g * V / (6.0 * std::numbers::pi * mu * a * U)), 1.0, 1e-14);
}

// Brenner's (1961) sphere-plane series (analytic/sphere_approach.hpp) against his Table 1, printed
// to 4 decimals (tolerance: half a unit there), and against Cox & Brenner's (1967) small-gap
// expansion 1/eps + ln(1/eps)/5 + 0.971, whose truncation is O(eps ln eps) (0.1 % at eps = 0.02).
TEST(SphereApproach, PlaneSeriesMatchesBrennerAndCoxBrenner) {
  const double alpha[6] = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  const double table[6] = {9.2518, 3.0361, 1.8375, 1.4129, 1.2220, 1.1252};
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(sphere_plane_lambda(std::cosh(alpha[i])), table[i], 5e-5) << alpha[i];
  for (double eps : {0.02, 0.01, 0.005}) {
    const double cb = 1 / eps + std::log(1 / eps) / 5 + 0.971;
    EXPECT_NEAR(sphere_plane_lambda(1 + eps) / cb, 1.0, 1e-3) << eps;
  }
}

// The two-sphere (free-surface) series against Jeffrey & Onishi's (1984) near field for equal
// spheres closing at relative speed 2U, F / (6 pi mu a U) = X11A - X12A = 1/(2 xi) + (9/20)
// ln(1/xi) + 1.345 (xi = h / a; their constants 0.9954 and -0.350), truncated at O(xi ln xi):
// 0.1 % at xi = 0.01; and its far field, the method of reflections for two spheres r = 2d apart
// moving oppositely, lambda = 1 + (3/2)(a/r) + (9/4)(a/r)^2 + O((a/r)^3): at d = 20 a the cubic
// term is 5e-5.
TEST(SphereApproach, PairSeriesMatchesJeffreyOnishiNearField) {
  for (double xi : {0.02, 0.01, 0.004}) {
    const double jo = 1 / (2 * xi) + 0.45 * std::log(1 / xi) + 1.345;
    EXPECT_NEAR(sphere_pair_lambda(1 + xi / 2) / jo, 1.0, 1e-3) << xi;
  }
  EXPECT_NEAR(sphere_pair_lambda(20.0), 1.0 + 1.5 / 40 + 2.25 / 1600, 1e-4);
  // The leading term is Cox's (3.3): F = 3 pi mu a^2 (2U) / (2 h).
  EXPECT_NEAR(sphere_pair_lambda(1 + 0.0005) * 0.001 * 2, 1.0, 0.01);
}
