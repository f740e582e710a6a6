// Physical units at the edge of the case file (issue 15): a value such as "1000 1/s",
// "5.7e-3 dyn/cm" or "7.8 um" is parsed into SI and its dimension, then turned into lattice units
// by dimensional analysis with the case's scales (docs/units.md):
//   length unit dx [m], time unit dt [s], mass unit m = rho dx^3 [kg] (rho: the physical density
//   of lattice density 1, the reference rho0 of units/lattice_units.hpp),
//   q_lattice = q_SI / (dx^L m^M dt^T)   for a quantity of dimension L^L M^M T^T.
// Units are whole symbols from one table (no prefix arithmetic): m cm mm um (µm, micron) nm;
// s ms us ns, Hz; kg g mg; N dyn; Pa mPa kPa; P (poise) cP; J erg. A unit expression is factors
// separated by spaces or '*', each with an optional integer power (cm^3, s^-1); everything after a
// single '/' is in the denominator ("kg/m s" = kg/(m s)); "1/s" is a rate.
// Limits: temperature, charge and angles are not dimensions here (rotations stay radians).
#pragma once

#include <string>

namespace lbfea::coupling::units {

/// Exponents of length, mass and time.
struct Dimension {
  int length = 0, mass = 0, time = 0;
  friend bool operator==(const Dimension&, const Dimension&) = default;
};

namespace dim {
inline constexpr Dimension None{0, 0, 0};
inline constexpr Dimension Length{1, 0, 0};
inline constexpr Dimension Time{0, 0, 1};
inline constexpr Dimension Rate{0, 0, -1};  ///< shear rate, frequency, angular velocity
inline constexpr Dimension Velocity{1, 0, -1};
inline constexpr Dimension Acceleration{1, 0, -2};
inline constexpr Dimension Density{-3, 1, 0};
inline constexpr Dimension Viscosity{-1, 1, -1};          ///< dynamic, Pa s
inline constexpr Dimension KinematicViscosity{2, 0, -1};  ///< m^2/s
inline constexpr Dimension Stress{-1, 1, -2};             ///< pressure, Young's modulus E, Pa
inline constexpr Dimension Tension{0, 1, -2};             ///< membrane modulus G_S, N/m = dyn/cm
inline constexpr Dimension Energy{2, 1, -2};              ///< bending stiffness k_b, J = dyn cm
inline constexpr Dimension ForceDensity{-2, 1, -2};       ///< body force per volume, N/m^3
inline constexpr Dimension Force{1, 1, -2};
inline constexpr Dimension Mass{0, 1, 0};
}  // namespace dim

/// "L^-1 M T^-1"; "dimensionless" for None.
std::string symbol(Dimension d);
/// "a dynamic viscosity (M L^-1 T^-1)" for the named dimensions above, else the symbol.
std::string describe(Dimension d);
/// A unit that writes this dimension, for messages: "Pa s", "1/s", "dyn/cm", ...
std::string example_unit(Dimension d);

/// A parsed physical value: its size in SI and its dimension.
struct Quantity {
  double si = 0.0;
  Dimension dim;
};

/// Parses "<number> <unit expression>". Throws std::invalid_argument with a sentence saying what
/// is wrong ("unknown unit \"cps\" (known: ...)", "has no unit", ...).
Quantity parse_quantity(const std::string& text);

/// The scales of a case: what one lattice spacing, time step and lattice density are in SI.
struct Scales {
  double dx_m = 1.0;
  double dt_s = 1.0;
  double rho_kg_m3 = 1.0;
  bool physical = false;  ///< set from physical inputs ([units] dx/viscosity/...), not defaults
  double mass_kg() const { return rho_kg_m3 * dx_m * dx_m * dx_m; }
  /// The SI size of one lattice unit of dimension d: dx^L m^M dt^T.
  double unit_si(Dimension d) const;
  double to_lattice(const Quantity& q) const { return q.si / unit_si(q.dim); }
  double to_si(double lattice, Dimension d) const { return lattice * unit_si(d); }
};

}  // namespace lbfea::coupling::units
