// Start-up advice for the explicit coupling of each particle type, from its modal analysis and the
// measured stability maps (README "Coupling stability", docs/stability/):
//  * the modal time step: T_min of the FE type against dt = coupling.solid_substeps (the paper's
//    rule dt < 0.1 T_min; Newmark's own limit dt / T_min <= 0.551 for beta = 1/6), warned past the
//    coupled limit dt / T_min = 1.34 that the inflated-sphere sweep ran up to;
//  * the added mass: a fluid-filled membrane needs a mass per area rho t >= 2 (2 / l_FEA)^2 (about
//    7 rho_f per node: the capsule's and inflated sphere's 3D sweeps), warned below it;
//  * sub-cycling: k > 1 raises the mass a membrane needs steeply (the 1D map), warned;
//  * corotational shells: their nonlinear force needs the paper's dt < 0.1 T_min, warned past it.
// The JSON it returns goes to summary.json's metrics.types.<name>; the advice is advice, never a
// stop.
#pragma once

#include <nlohmann/json.hpp>

#include "coupling_protocol/run/run.hpp"
#include "solid_fea/app/solid_case.hpp"

namespace lbfea::solid {

/// What the coupling asks of a type's time step.
struct CouplingStep {
  long substeps = 1;  ///< k: the solid's dt in lattice steps
  double newmark_beta = 0.25, newmark_gamma = 0.5;
};

/// Measured limits the advice compares with (where each comes from: the header above).
struct StabilityLimits {
  double dt_over_t_min = 1.34;    ///< coupled membrane, beta = 1/4 (docs/stability/sphere_3d.md)
  double node_mass_factor = 2.0;  ///< rho t >= factor (2 / l_FEA)^2
  /// Corotational types: the paper's dt < 0.1 T_min, which the corotated step needs (test
  /// Corotation.AStiffShellNeedsThePapersTimeStep).
  double corotated_dt_over_t_min = 0.1;
};

/// The type's summary (mesh, material, modal analysis, mass per area, advice), logging warnings.
nlohmann::json advise_type(const TypeDescription& type, const CouplingStep& step,
                           coupling::Log& log, const StabilityLimits& limits = {});

/// The smallest mass per area the explicit coupling of a membrane of mean edge l_fea runs with.
double membrane_areal_mass_limit(double l_fea, const StabilityLimits& limits = {});

}  // namespace lbfea::solid
