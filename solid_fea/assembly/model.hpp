// One particle type's finite-element model (paper (2.4)-(2.8)): nodes, elements, section, and the
// global matrices summed from the element ones. K and M are invariant in the body-fixed frame of
// section 2.2, so each type assembles them once.
//
// DOF numbering: node-major, dofs_per_node() per node: shells (u, v, w, theta_x, theta_y, theta_z),
// tetrahedra (u, v, w). Rayleigh damping (2.8): C = alpha M + beta K with
// zeta(omega) = (alpha / omega + beta omega) / 2; from_ratios() matches two target ratios.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "solid_fea/element/material.hpp"
#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

enum class ElementKind { Shell3, Tet4 };

struct FeModel {
  ElementKind kind = ElementKind::Shell3;
  std::vector<Vec3> nodes;
  std::vector<std::array<int, 3>> triangles;  ///< shell elements (kind Shell3)
  std::vector<std::array<int, 4>> tets;       ///< solid elements (kind Tet4)
  ShellSection shell;                         ///< kind Shell3
  Elastic solid;                              ///< kind Tet4

  int dofs_per_node() const { return kind == ElementKind::Shell3 ? 6 : 3; }
  int dofs() const { return dofs_per_node() * static_cast<int>(nodes.size()); }
  static FeModel shell_model(const SurfaceMesh& m, const ShellSection& s);
  static FeModel solid_model(const VolumeMesh& m, const Elastic& e);
};

SparseMatrix assemble_stiffness(const FeModel& model);
SparseMatrix assemble_mass(const FeModel& model, MassKind kind);

struct Rayleigh {
  double alpha = 0, beta = 0;
  /// Coefficients giving damping ratio zeta1 at omega1 and zeta2 at omega2 (omega1 != omega2).
  static Rayleigh from_ratios(double zeta1, double omega1, double zeta2, double omega2);
  double ratio(double omega) const { return 0.5 * (alpha / omega + beta * omega); }
};

/// Nodal forces of a uniform pressure P on the triangles (outward normals: P > 0 inflates),
/// P A n / 3 per node of each triangle, on the DOF layout of `model` (translations only).
Eigen::VectorXd pressure_load(const FeModel& model,
                              const std::vector<std::array<int, 3>>& triangles,
                              const std::vector<Vec3>& positions, double pressure);

/// Translational mass of each node (row sums of M's translational block).
std::vector<double> node_masses(const FeModel& model, const SparseMatrix& M);

}  // namespace lbfea::solid
