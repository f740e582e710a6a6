// 4-node linear tetrahedron (paper figure 1(a)), 3 DOF per node (u, v, w), linear isotropic
// elasticity, constant strain. Mass lumped (rho V / 4 per node) or consistent (rho V / 20 x
// [2 on the diagonal, 1 off]). Small strains only (body frame of section 2.2).
#pragma once

#include <array>

#include <Eigen/Core>

#include "solid_fea/element/material.hpp"
#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

using Mat12 = Eigen::Matrix<double, 12, 12>;

/// Strain-displacement matrix (engineering strains xx, yy, zz, yz, xz, xy) and volume.
Eigen::Matrix<double, 6, 12> tet4_B(const std::array<Vec3, 4>& x, double* volume = nullptr);
Eigen::Matrix<double, 6, 6> isotropic_D(const Elastic& m);
Mat12 tet4_stiffness(const std::array<Vec3, 4>& x, const Elastic& m);
Mat12 tet4_mass(const std::array<Vec3, 4>& x, const Elastic& m, MassKind kind);

}  // namespace lbfea::solid
