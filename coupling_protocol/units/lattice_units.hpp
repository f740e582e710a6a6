// Lattice units and the relations between them, in one place (paper section 2.1): dx = dt = 1,
// reference density rho0 = 1, sound speed c_s^2 = 1/3, and the BGK/TRT viscosity
//   nu = c_s^2 (tau - 1/2) = (tau - 1/2) / 3,   mu = rho nu.
// Also the fluid's defaults that the solid reads for its nondimensional keys (interface/
// flow_scales.hpp): the fluid's schema declares its keys with these same constants, so the two
// solvers cannot disagree on a default. Physical (SI) units enter only at the edges ([units]).
#pragma once

namespace lbfea::coupling::units {

inline constexpr double kReferenceDensity = 1.0;  ///< rho0
inline constexpr double kSoundSpeedSquared = 1.0 / 3.0;

/// Kinematic viscosity of relaxation time tau: (tau - 1/2) / 3 (written so, bit for bit,
/// everywhere).
constexpr double kinematic_viscosity(double tau) {
  return (tau - 0.5) / 3.0;
}
/// Dynamic viscosity of fluid of density rho at relaxation time tau.
constexpr double dynamic_viscosity(double tau, double rho = kReferenceDensity) {
  return rho * kinematic_viscosity(tau);
}
/// The relaxation time that gives kinematic viscosity nu.
constexpr double relaxation_time(double nu) {
  return 0.5 + 3.0 * nu;
}

/// A membrane interior's relaxation time from the case's fluid.interior_tau (0 = not given) or
/// fluid.interior_viscosity (dynamic, lattice units; 0 = not given; nu_in = mu_in / rho_in with
/// fluid.interior_density), else the exterior tau. The fluid rejects a case that gives both.
constexpr double interior_relaxation_time(double interior_tau, double interior_viscosity,
                                          double tau, double interior_density = 1.0) {
  if (interior_viscosity > 0.0) return relaxation_time(interior_viscosity / interior_density);
  return interior_tau > 0.0 ? interior_tau : tau;
}

/// The fluid's defaults for the keys the solid reads ([fluid] in a coupled case).
namespace fluid_defaults {
inline constexpr double tau = 0.8;
inline constexpr double interior_tau = 0.0;        ///< 0: a membrane's inside has the exterior tau
inline constexpr double interior_viscosity = 0.0;  ///< 0: from interior_tau
inline constexpr double interior_density = 1.0;
inline constexpr const char* face = "periodic";
}  // namespace fluid_defaults

}  // namespace lbfea::coupling::units
