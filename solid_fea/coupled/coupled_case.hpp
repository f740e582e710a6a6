// The [solid] keys and cross-key checks of a coupled case (one with [fluid] too). The solid's
// time step follows from coupling.solid_substeps (dt = k lattice steps), so a coupled case does
// not set solid.dt; the other checks: a transient analysis, what solid.capillary_number and an
// oscillator need, the spreading the traffic allows, the placement of the particles in the box
// (scene.hpp) and what the solid.verify study needs (verification.hpp).
#pragma once

#include "coupling_protocol/case/case_file.hpp"

namespace lbfea::solid {

/// Adds the coupled-run keys to [solid].
void add_coupled_keys(coupling::Schema& schema);
/// Cross-key checks of a coupled case (InputError naming the key).
void check_coupled_case(const coupling::Case& c);
/// Comment lines for the resolved [solid]: per particle type its radius a (a sphere's radius, an
/// RBC's major radius D/2, an ellipsoid's largest semi-axis), Re_p = rho gammadot a^2 / mu and, for
/// shells, G_S and Ca_G = mu gammadot a / G_S (coupling_protocol/units/dimensionless.hpp); with
/// physical [units] also in SI. Empty without [fluid].
std::vector<std::string> dimensionless_report(const coupling::Case& c);

}  // namespace lbfea::solid
