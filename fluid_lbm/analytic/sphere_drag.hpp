// Stokes drag on a simple-cubic array of fixed spheres (radius a, cell side L, solid fraction
// phi = 4 pi a^3 / (3 L^3)) driven by a mean flow: F = 6 pi mu a U K(phi), with U the superficial
// velocity (the flow rate per unit area: the velocity averaged over the whole cell, zero inside
// the sphere). Hasimoto (1959) derived the dilute terms; Sangani & Acrivos (1982, Int. J.
// Multiphase Flow 8, 343, eq. for the simple cubic array) extended the series:
//   1/K = 1 - 1.7601 phi^(1/3) + phi - 1.5593 phi^2 + 3.9799 phi^(8/3) - 3.0734 phi^(10/3) + O(phi^(11/3)),
// which they report accurate to within about 1 % up to phi ~ 0.3 (the neglected terms).
// In a periodic lattice-Boltzmann box a body force g per unit fluid volume drives the flow; at
// steady state the particle carries the whole body force, F = g V_fluid (momentum balance).
#pragma once

#include <cmath>
#include <numbers>

namespace lbfea::fluid::analytic {

inline double hasimoto_k(double phi) {
  const double x = std::cbrt(phi);
  const double inv = 1.0 - 1.7601 * x + phi - 1.5593 * phi * phi + 3.9799 * std::pow(x, 8) -
                     3.0734 * std::pow(x, 10);
  return 1.0 / inv;
}

inline double sphere_fraction(double a, double lx, double ly, double lz) {
  return 4.0 / 3.0 * std::numbers::pi * a * a * a / (lx * ly * lz);
}

}  // namespace lbfea::fluid::analytic
