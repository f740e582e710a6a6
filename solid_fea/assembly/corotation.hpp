// Corotational internal forces of the flat shell (shell3.hpp): an option beside the paper's linear
// shell (solid.type.corotational), for membranes whose triangles turn far against their
// particle's body frame (a red cell crowded in a dense suspension: 5-40 degrees,
// docs/validation/suspension_small.md).
//
// Why: the linear shell's strain of a triangle turned by theta misses the turn's stretch
// (1 - cos theta, about theta^2 / 2 in the plane), so a turned triangle can grow its area without
// elastic energy, and a turned triangle at its rest shape has a spurious strain energy of order
// theta^4. Section 2.2 of the paper takes out the particle's mean rotation (body_frame.hpp) and
// keeps the linear element; it notes elemental co-rotational procedures (Rankin & Brogan 1986) for
// large rotations but uses them only for the frame. Here each triangle's own rotation is taken out
// before its linear stiffness acts (element-independent corotation, without the consistent
// tangent):
//   R_e   the triangle's rotation from its reference to its current place: the current plane's
//         normal, and in the plane the polar rotation of the triangle's deformation gradient
//         (so the result does not depend on which edge is first);
//   u_d   = R_e^T (p_i - p_c) - (X_i - X_c) per node (p current, X reference, c the centroids),
//           theta_d = log(R_e^T exp(theta_i)) per node's rotation;
//   U_e   = [u_d, theta_d]^T K_e [u_d, theta_d] / 2,
//   f_e   = dU_e / d[p, theta], exactly (the consistent internal force, without which the released
//           cell of test Corotation.ACurledCellReleasedKeepsItsEnergy gains or loses 15 % of its
//           energy): with [f_d, m_d] = K_e [u_d, theta_d] per node,
//             moments  J(theta_i)^T R_e J(theta_d)^-T m_d   (J the left Jacobian of SO(3): the
//                      nodal rotations are additive coordinates, integrated as such by Newmark),
//             forces   R_e f_d - G_i^T M   (G_i = dOmega / dp_i, the spin of R_e against node i's
//                      motion; M = sum (p_i - p_c) x R_e f_d + R_e J(theta_d)^-T m_d, the moment
//                      that R_e's own turn takes out; f_e is then self-equilibrated).
// The Newmark operator K' keeps the linear K (factorised once, as the paper's speed needs): the
// step's load carries the difference f_corot(x) - K x, evaluated at the Newmark predictor
// x + h v + h^2 a / 2 (ParticleSystem::step_corotated; at the step's start it would lag the
// motion and feed energy into every mode). The difference is second order in the displacements,
// so small ones give the linear shell's result, and a rigid turn of any size of one triangle
// costs no energy. The step is the trapezoidal rule on a nonlinear force: it needs the paper's
// dt < 0.1 T_min (test Corotation.AStiffShellNeedsThePapersTimeStep).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "solid_fea/assembly/model.hpp"
#include "solid_fea/element/shell3.hpp"

namespace lbfea::solid {

using Vec18 = Eigen::Matrix<double, 18, 1>;

/// The left Jacobian of SO(3): exp(theta + d) = exp(J(theta) d) exp(theta) to first order in d;
/// a generalized moment on a rotation vector theta is J(theta)^T times the spatial moment.
Eigen::Matrix3d left_jacobian(const Vec3& theta);
Eigen::Matrix3d inverse_left_jacobian(const Vec3& theta);

class CorotatedShells {
 public:
  /// `model`: a shell model in its body frame (the frame the displacements are measured in).
  explicit CorotatedShells(const FeModel& model);

  /// One element's rotation and deformation at the displacements x (x[r * stride] is DOF r).
  struct Local {
    Eigen::Matrix3d rotation;  ///< R_e, reference -> current
    Vec18 deformation;         ///< [u_d, theta_d] per node, reference axes
    Vec18 linear;              ///< the element's DOFs of x, as the linear shell sees them
    std::array<Vec3, 3> p;     ///< current positions
    Eigen::Matrix3d frame;     ///< current shell frame (rows: local axes)
    Eigen::Matrix2d F2;        ///< in-plane deformation gradient, in the two frames
    std::array<const Eigen::Matrix3d*, 3> jacobian;  ///< J(theta_i) of the element's nodes
  };

  /// Adds -(f_corot(x) - K x) to force[r * force_stride] for every DOF r (x[r * x_stride]): the
  /// linear step's load then carries the corotated internal force in place of K x. Returns the
  /// largest element strain at x (max_strain).
  double add_correction(const double* x, long x_stride, double* force, long force_stride) const;
  /// The largest element strain at x: over elements, the rms of |u_d| over the element's nodes
  /// divided by the element's size (the rms distance of its reference nodes from their
  /// centroid), so a uniform stretch by e gives e. Rotations of any size give 0.
  double max_strain(const double* x, long stride) const;
  /// Corotated strain energy: sum of U_e.
  double energy(const double* x, long stride) const;
  /// Corotated internal force f_corot(x) (tests).
  Eigen::VectorXd internal_force(const double* x, long stride) const;

  std::size_t elements() const { return tri_.size(); }

 private:
  struct Element {
    std::array<int, 3> node;
    std::array<Vec3, 3> X;          ///< reference positions
    Eigen::Matrix3d frame;          ///< reference shell frame (rows: local axes)
    Eigen::Matrix2d edges_inverse;  ///< inverse of the reference edges (local 2D, as columns)
    double size;                    ///< rms distance of the reference nodes from their centroid
  };
  /// Per node, once per evaluation (a node is shared by about six triangles): exp(theta_i) and
  /// the left Jacobian J(theta_i).
  struct Nodal {
    std::vector<Eigen::Matrix3d> turn, jacobian;
  };
  Local local(std::size_t e, const double* x, long stride, const Nodal& nodal) const;
  double strain(std::size_t e, const Local& l) const;
  /// dU_e / d(element DOFs), the element's consistent internal force.
  Vec18 element_force(std::size_t e, const Local& l) const;
  template <class Visit>
  void each_element(const double* x, long stride, Visit&& visit) const;

  long nodes_ = 0;
  std::vector<Element> tri_;
  std::vector<Mat18> K_;
};

}  // namespace lbfea::solid
