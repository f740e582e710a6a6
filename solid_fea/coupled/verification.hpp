// The paper's coupled single-particle checks (solid.verify), one small description each: what the
// study needs from the case (checked before the run, InputError naming solid.verify) and how its
// reference and error are computed from the run (the metrics go to summary.json: study, reference,
// reference_meaning, value, relative_error, and what else the study reports).
//   capsule_shear    3.2  Taylor D = (5/4)(2 + nu)/(1 + nu) Ca_G (Barthes-Biesel & Rallison 1981)
//   inflated_sphere  3.1  Delta R = P R^2 (1 - nu) / (2 E t), P the mean outward traction
//   settling_sphere  3.3  U / U0 within the Haberman & Sayre tube bracket of the square duct
//   sphere_stresslet 3.5  S12 = (5/6) pi mu D^3 E12 (Batchelor & Green 1972, dilute)
//   pair_passing     2.5  two particles passing in wall-bounded shear: no overlap, the half-turn
//                         symmetry of their trajectories, the smallest gap and lateral shift
//   cubic_array      3.5  a simple-cubic array of rigid spheres held in place between held
//                         Lees-Edwards faces (Fig. 11): beta = mu_r against an independent
//                         Stokes solution (cubic_array_reference.hpp), and how force- and
//                         torque-free the spheres are (their velocity and spin against the mean
//                         flow's, the residual force and torque)
//   rbc_deformation  3.6  a red cell in the 'wheel' orientation (its axis along the vorticity z) in
//                         shear: the deformation index DI (3.5) = (D1 - D2)/(D1 + D2) of its
//                         outline seen along z, beside the elliptic estimate (3.6) from D1 alone
//                         (the paper finds (3.6) 1 % below (3.5)); against Ca_G for Fig. 12,
//                         between moving walls (b) or in a flow chamber driven by a body force (a)
// Averages are over the summary's window (solid.average_steps). docs/formulas.md gives each
// reference's definitions and range.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"
#include "solid_fea/coupled/scene.hpp"

namespace lbfea::solid {

/// What a study reads from a finished run.
struct StudyInputs {
  const coupling::Case& c;
  const CoupledScene& scene;
  const ParticleDiagnostics& diagnostics;
  const nlohmann::json& particle0;  ///< summary.json's metrics.particles[0] (window averages)
  coupling::protocol::FlowScales flow;
  Vec3 gravity = Vec3::Zero();
  long average_from = 0;
};

struct CoupledStudy {
  Study id;           ///< its solid.verify word is to_string(id)
  const char* paper;  ///< section
  /// Cross-key requirements (CaseTable::fail on solid.verify).
  void (*check)(const coupling::Case& c);
  /// Adds reference, value, relative_error (and the study's other figures) to `metrics`.
  void (*evaluate)(const StudyInputs& in, nlohmann::json& metrics);
};

/// The coupled studies, in one table.
const std::vector<CoupledStudy>& coupled_studies();
/// The study solid.verify names, or null (none, or a standalone study).
const CoupledStudy* coupled_study(const coupling::Case& c);

}  // namespace lbfea::solid
