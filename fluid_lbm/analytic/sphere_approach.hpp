// Stokes resistance of a sphere closing on a plane and of two equal spheres closing on each other
// along their line of centres, the exact bispherical-coordinate series of Brenner (1961, Chem.
// Engng Sci. 16, 242), for the references of paper 3.4 (figure 9) and its wall counterpart.
//
// One definition: a sphere of radius a moves at speed U towards a plane (or, two spheres each move
// at U towards each other, relative speed 2U); the force on it is F = 6 pi mu a U lambda(alpha),
// cosh alpha = d / a, d the distance from its centre to the plane (for two spheres, to the
// midplane: d = a + h/2, h the gap between the surfaces).
//   rigid plane  lambda = (4/3) sinh a sum_n n(n+1)/((2n-1)(2n+3))
//                         [(2 sinh (2n+1)a + (2n+1) sinh 2a) / (4 sinh^2 (n+1/2)a - (2n+1)^2 sinh^2
//                         a) - 1]
//   two spheres  the midplane is a plane of symmetry: no normal velocity and no shear stress (a
//   free
//                surface). Brenner's free-surface series, which Maude (1961) also gives for two
//                equal spheres:
//                lambda = (4/3) sinh a sum_n n(n+1)/((2n-1)(2n+3))
//                         [(4 cosh^2 (n+1/2)a + (2n+1)^2 sinh^2 a) / (2 sinh (2n+1)a - (2n+1) sinh
//                         2a) - 1]
// Checks (tests/fluid/test_sphere_drag.cpp): the plane's series against Brenner's table (9.2518 at
// alpha = 0.5 ... 1.1252 at 3) and Cox & Brenner's (1967) small-gap expansion 1/eps + ln(1/eps)/5 +
// 0.971 (eps = h/a); the two spheres' against Jeffrey & Onishi's (1984) near field X11A - X12A =
// 1/(2 xi) + (9/20) ln(1/xi) + 1.345 (xi = h/a), whose leading term is Cox's (3.3).
#pragma once

#include <cmath>

namespace lbfea::fluid::analytic {

namespace detail {
template <class Bracket>
double brenner_series(double alpha, Bracket bracket) {
  double sum = 0.0;
  for (int n = 1; (2 * n + 1) * alpha < 600.0; ++n) {
    const double term = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0)) * (bracket(n) - 1.0);
    sum += term;
    if (std::abs(term) < 1e-17 * std::abs(sum)) break;
  }
  return 4.0 / 3.0 * std::sinh(alpha) * sum;
}
}  // namespace detail

/// lambda of a sphere moving towards a rigid plane; d / a = distance of its centre from the plane.
inline double sphere_plane_lambda(double d_over_a) {
  const double a = std::acosh(d_over_a);
  return detail::brenner_series(a, [a](int n) {
    const double k = 2.0 * n + 1.0;
    return (2.0 * std::sinh(k * a) + k * std::sinh(2.0 * a)) /
           (4.0 * std::pow(std::sinh((n + 0.5) * a), 2) - k * k * std::pow(std::sinh(a), 2));
  });
}

/// lambda of each of two equal spheres moving towards each other at equal speed; d / a = 1 +
/// h/(2a).
inline double sphere_pair_lambda(double d_over_a) {
  const double a = std::acosh(d_over_a);
  return detail::brenner_series(a, [a](int n) {
    const double k = 2.0 * n + 1.0;
    return (4.0 * std::pow(std::cosh((n + 0.5) * a), 2) + k * k * std::pow(std::sinh(a), 2)) /
           (2.0 * std::sinh(k * a) - k * std::sinh(2.0 * a));
  });
}

}  // namespace lbfea::fluid::analytic
