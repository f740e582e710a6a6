// beta(phi) of a simple-cubic array of rigid spheres, shear along the cube axes (paper Fig. 11):
// the independent Stokes solution of the periodic cell that `scripts/reference-cubic-array`
// computes with FreeFem++ (Taylor-Hood P2/P1 tetrahedra on one eighth of the cell, the pure-strain
// problem of force- and torque-free spheres; its own check: the drag through the same array
// within 0.05 % of Zick & Homsy 1982). docs/validation/cubic_array_reference.md gives the method,
// the meshes and the fits; the table below is its finest-mesh beta (the dissipation) and its
// stated uncertainty (the larger of the Richardson step and the gap to the cross-section stress).
// The published tables (Nunan & Keller 1984; Zuzovsky, Adler & Brenner 1983) were not at hand.
#pragma once

#include <optional>

namespace lbfea::solid {

struct CubicArrayBeta {
  double beta = 0.0;
  double uncertainty = 0.0;  ///< the table's, plus the interpolation's between its points
};

/// The reference at volume fraction phi (sphere volume over cell volume), from phi = 0.005 to 0.5:
/// the table's value at its points; between them, linear interpolation, whose error is estimated
/// as the gap to the parabola through the nearest three points and added to the uncertainty.
/// Empty outside the table.
std::optional<CubicArrayBeta> cubic_array_beta(double phi);

}  // namespace lbfea::solid
