// Body-fixed frame of one particle (paper section 2.2): origin at the centre of mass, orientation
// from the average angular displacement of the nodes. Positions in the lab are
// r_i = c + R (X_i + x_i), X_i the reference node (centre of mass at the origin), x_i the small
// body-frame displacement; forces are rotated in with R^T, positions and velocities out with R.
//
// FrameFit::fit() gives the mass-weighted mean displacement d and the mean angular displacement
// theta, the least-squares rotation of the nodes about the centre of mass:
//   J theta = sum_i m_i X_i x (x_i - d),  J = sum_i m_i (|X_i|^2 I - X_i X_i^T) (+ rotary inertia),
// which the particle system moves from x into the frame (c += R d, R <- R exp(theta)), so the
// deformation left in x stays small however large the rigid motion.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lbfea::solid {

struct Pose {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< body -> lab
};

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& theta);  ///< exp of the skew matrix

/// Mass data of a type's reference nodes, precomputed once.
struct FrameFit {
  std::vector<Eigen::Vector3d> X;  ///< reference nodes, centre of mass at the origin
  std::vector<double> m;           ///< translational node masses
  std::vector<double> rotary;      ///< rotary inertia per node (shells), empty for tetrahedra
  double total = 0;
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();  ///< inertia tensor of the reference shape
  Eigen::Matrix3d J_inverse = Eigen::Matrix3d::Zero();
  FrameFit() = default;
  FrameFit(std::vector<Eigen::Vector3d> X_, std::vector<double> m_,
           std::vector<double> rotary_ = {});
  double rms_radius() const { return std::sqrt((J.trace() / 2) / total); }
  /// x: translational displacement of node i = x[stride * i + k], k = 0..2.
  void fit(const double* x, long dof_stride, long elem_stride, Eigen::Vector3d& d,
           Eigen::Vector3d& theta) const;
};

}  // namespace lbfea::solid
