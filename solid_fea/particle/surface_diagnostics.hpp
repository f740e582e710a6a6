// Per-particle diagnostics of a closed triangulated surface (paper sections 3.2, 3.5, 3.6).
//
//  * enclosed volume, area and volume centroid (divergence theorem, exact for the polyhedron);
//  * the volume's second-moment tensor J = int (x - c)(x - c)^T dV, and from it the equivalent
//    ellipsoid: for an ellipsoid of semi-axes a_k, J = (V / 5) diag(a_k^2), so a_k = sqrt(5 l_k /
//    V) with l_k the eigenvalues of J;
//  * Taylor deformation D = (L - B) / (L + B) and inclination of the long axis, from the 2 x 2
//  block
//    of J in the shear plane (flow axis, gradient axis) (paper eq. 3.2's measure, figure 6);
//  * the side profile seen along one axis (paper eqs. 3.5, 3.6, an RBC in the 'wheel' orientation
//    seen along the vorticity axis): the outline is the convex hull of the projected nodes (exact
//    for a convex polyhedron: a triangle projects onto the hull of its corners), and D1, D2 the
//    axes of its equivalent ellipse, the ellipse of the same area and second moments (a filled
//    ellipse of semi-axes a, b has J = (A / 4) diag(a^2, b^2)), as an ellipse fitted to a
//    photograph's outline. The largest node-to-node distance and the width across it were tried
//    first: they jump as the longest pair of corners changes (DI by 0.01 between two rows of a
//    cell at D = 16), and read 0.014 for the undeformed cell, whose outline is a polygon;
//  * the stresslet (paper eq. 3.4), S = sum_links 1/2 (x f^T + f x^T)
//    - mu_v int (u n^T + n u^T) dA, from the link forces f acting on the particle at the link
//    crossings x (relative to the centroid) and the surface velocity u; the trace is removed
//    (the isotropic part is a pressure, not a stresslet). mu_v is mu for a solid particle and
//    mu - mu_in for a fluid-filled membrane, whose link sum is the net traction of both sides
//    (solid_fea/coupled/particle_diagnostics.hpp chooses it).
//
// Units: lattice units. Triangles are oriented with outward normals (counter-clockwise seen from
// outside); a surface of the other orientation gives a negative volume, reported as an error.
#pragma once

#include <cstdint>
#include <span>

#include <Eigen/Dense>

namespace lbfea::solid {

struct SurfaceMeasures {
  double volume = 0;
  double area = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();       ///< centre of the enclosed volume
  Eigen::Matrix3d second_moment = Eigen::Matrix3d::Zero();  ///< J about the centroid
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();      ///< equivalent ellipsoid, descending
};

/// Volume, area, centroid, second moment and equivalent-ellipsoid semi-axes.
/// `xyz` holds node coordinates (x0 y0 z0 x1 ...), `triangles` three node ids each.
SurfaceMeasures measure_surface(std::span<const double> xyz,
                                std::span<const std::int32_t> triangles);

struct TaylorDeformation {
  double D = 0;  ///< (L - B) / (L + B)
  double inclination_rad =
      0;  ///< long axis angle from the flow axis, towards the gradient axis, in (-pi/2, pi/2]
  double L = 0, B = 0;  ///< long and short semi-axes in the shear plane
};

/// Taylor deformation in the plane of `flow_axis` and `gradient_axis` (0 = x, 1 = y, 2 = z).
TaylorDeformation taylor_deformation(const SurfaceMeasures& m, int flow_axis, int gradient_axis);

struct SideProfile {
  double D1 = 0;               ///< major axis of the outline's equivalent ellipse
  double D2 = 0;               ///< its minor axis
  double major_angle_rad = 0;  ///< D1's direction in the view plane, in [0, pi)
  double area = 0;             ///< the outline's area
};

/// The outline of the nodes `xyz` projected along `view_axis` (0 = x, 1 = y, 2 = z) onto the plane
/// of the other two axes, taken in cyclic order (view z: x, y).
SideProfile side_profile(std::span<const double> xyz, int view_axis);

/// The stresslet of one particle (eq. 3.4), trace-free. `link_points` and `link_forces` are
/// 3 per link (the force the fluid exerts on the particle at the crossing); `velocities` are the
/// surface nodes' velocities (3 per node; may be empty for a particle at rest);
/// `velocity_coefficient` mu_v of the velocity term (mu, or mu - mu_in for a membrane).
Eigen::Matrix3d stresslet(std::span<const double> link_points, std::span<const double> link_forces,
                          const Eigen::Vector3d& centroid, std::span<const double> xyz,
                          std::span<const std::int32_t> triangles,
                          std::span<const double> velocities, double velocity_coefficient);

}  // namespace lbfea::solid
