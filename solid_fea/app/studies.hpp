// Verification studies with analytic references (formulas.md), shared by the validation tests
// and the verification cases (cases/shell_inflation_static.toml, shell_breathing.toml,
// plate_bending.toml):
//  * shell_inflation: free thin sphere under internal pressure P (static, 3-2-1 supports):
//    Delta R = P R^2 (1 - nu) / (2 E t), measured as the mean radial node displacement;
//  * plate_bending: simply supported square plate a x a under uniform load q (static): centre
//    deflection w = 0.00406 q a^4 / D (Timoshenko & Woinowsky-Krieger, table 8: alpha = 0.00406);
//  * shell_breathing: free thin sphere in vacuo, T = 2 pi R sqrt(rho (1 - nu) / (2 E)), from the
//    modal analysis (the mode with the largest mass-weighted projection on a uniform radial
//    field) and from a transient run (mean radius released from a uniform radial displacement,
//    period from upward zero crossings).
#pragma once

#include <vector>

#include "solid_fea/element/material.hpp"
#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

struct StudyPoint {
  double l_fea = 0;  ///< measured mean edge length
  double value = 0;  ///< measured quantity
  double reference = 0;
  double relative_error() const { return (value - reference) / reference; }
  MeshQuality mesh;
};

double inflation_reference(double radius, const ShellSection& s, double pressure);
StudyPoint shell_inflation(double radius, double l_fea, const ShellSection& s, double pressure);

double plate_reference(double side, const ShellSection& s, double load);
StudyPoint plate_bending(double side, int squares_per_side, const ShellSection& s, double load);

double breathing_reference(double radius, const ShellSection& s);
struct BreathingResult {
  StudyPoint modal, transient;
  double omega_max = 0;  ///< highest frequency of the mesh
  int rigid_modes = 0;
};
/// `dt_per_period`: transient steps per reference period; `periods`: how many to run.
BreathingResult shell_breathing(double radius, double l_fea, const ShellSection& s,
                                double dt_per_period = 200, double periods = 6,
                                bool transient = true);

/// Least-squares slope of log|error| against log h.
double observed_order(const std::vector<double>& h, const std::vector<double>& error);

}  // namespace lbfea::solid
