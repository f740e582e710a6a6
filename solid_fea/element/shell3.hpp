// 3-node flat shell element (paper figure 1(b)): 6 DOF per node (u, v, w, theta_x, theta_y,
// theta_z in global axes), linear elastic, constant thickness.
//
//  * membrane: constant-strain triangle (CST), plane stress;
//  * bending: discrete Kirchhoff triangle (DKT, Batoz, Bathe & Ho 1980): quadratic normal rotations
//    constrained to Kirchhoff at the corners and mid-sides; exact for constant curvature, converges
//    to thin-plate (Kirchhoff) theory; no transverse shear (thin shells only, t << element size);
//  * drilling: a small penalty on theta_z minus the membrane's in-plane rotation, which keeps rigid
//    rotations energy-free;
//  * mass: lumped (rho t A / 3 per node) or consistent (CST) translational mass; rotary inertia
//    lumped, rho t^3 / 12 * A / 3 per node for each axis.
// Computed in the element frame (x along edge 1-2, z along the normal) and rotated to global axes.
// Valid for small strains and rotations in the particle's body frame.
#pragma once

#include <array>

#include <Eigen/Core>

#include "solid_fea/element/material.hpp"
#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

using Mat18 = Eigen::Matrix<double, 18, 18>;

/// Element frame: rows are the local x, y, z axes in global coordinates.
Eigen::Matrix3d shell_frame(const std::array<Vec3, 3>& x);

Mat18 shell_stiffness(const std::array<Vec3, 3>& x, const ShellSection& s);
Mat18 shell_mass(const std::array<Vec3, 3>& x, const ShellSection& s, MassKind kind);

/// Local (element-frame) parts, exposed for tests: 6x6 membrane on (u, v) per node, 9x9 bending on
/// (w, theta_x, theta_y) per node, both for a triangle in the xy plane.
Eigen::Matrix<double, 6, 6> cst_stiffness(const std::array<Eigen::Vector2d, 3>& p, const Elastic& m,
                                          double t);
Eigen::Matrix<double, 9, 9> dkt_stiffness(const std::array<Eigen::Vector2d, 3>& p, const Elastic& m,
                                          double t);

}  // namespace lbfea::solid
