// The dimensionless groups of a scene (paper 3.2, 3.6, 4.2), computed here so that the fluid, the
// solid and the orchestrator report the same numbers from the same case:
//   Ca_G = mu gammadot a / G_S        capillary number (G_S the membrane shear modulus, a radius)
//   Re_p = rho gammadot a^2 / mu      particle Reynolds number
//   Ma   = U / c_s, c_s^2 = 1/3       Mach number of the fastest boundary speed U
// All three are ratios, so lattice and SI inputs give the same value. Which radius a is used is the
// caller's choice, stated where it reports: the solid uses a sphere's radius, an RBC's major radius
// D/2 (issue 15; the paper's Ca_G-to-shear-rate pairs in 4.2 imply a = 3.48 um rather than 3.9 um,
// see docs/units.md) and an ellipsoid's largest semi-axis.
// A physical case ([units] with physical scales) whose Mach number exceeds units.max_mach (0.1) is
// an input error: the lattice's compressibility error grows as Ma^2.
#pragma once

#include <string>
#include <vector>

#include "coupling_protocol/case/case_file.hpp"

namespace lbfea::coupling::units {

constexpr double capillary_number(double mu, double shear_rate, double radius, double G_s) {
  return mu * shear_rate * radius / G_s;
}
constexpr double particle_reynolds_number(double rho, double shear_rate, double radius, double mu) {
  return rho * shear_rate * radius * radius / mu;
}
/// U / c_s with c_s = 1/sqrt(3) (lattice units).
double mach_number(double speed);

/// The case's Mach number from its [fluid] boundaries (0 without a [fluid] section).
double case_mach_number(const Case& c);
/// InputError (exit 2) when a physical case's Mach number exceeds units.max_mach, naming the
/// fluid key that sets the speed and what lowers it.
void check_mach(const Case& c);
/// Comment lines for the resolved [units]: the Mach number, the shear rate in 1/s and the
/// boundary speed in m/s (empty without a [fluid] section).
std::vector<std::string> flow_report(const Case& c);

}  // namespace lbfea::coupling::units
