// The exact gap between two triangulated surfaces: the smallest distance between any point of one
// and any point of the other, from the triangle pairs (0 when they touch or cross). What the
// packer reports as the minimum surface gap (packing.hpp), independent of its convex-hull test.
//
// Triangle to triangle: 0 when an edge of either crosses the other; else the smallest of the six
// vertex-to-triangle and nine edge-to-edge distances (Ericson, Real-Time Collision Detection,
// 5.1.5 and 5.1.9). Pairs farther apart than the best found so far are culled by bounding boxes,
// which changes only the cost. Lattice units.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

namespace lbfea::solid::packing {

using Triangles = std::vector<std::array<int, 3>>;

/// Distance between triangles (a0, a1, a2) and (b0, b1, b2).
double triangle_distance(const Eigen::Vector3d* a, const Eigen::Vector3d* b);

/// Smallest distance between the surfaces (xa, ta) and (xb, tb), lab frame; pairs of triangles
/// farther than `cutoff` apart are skipped, so a result >= cutoff means only "at least cutoff".
double surface_gap(const Eigen::Matrix3Xd& xa, const Triangles& ta, const Eigen::Matrix3Xd& xb,
                   const Triangles& tb, double cutoff);

/// True when point p is inside the closed, outward surface (x, t): its winding number, the
/// solid angle the surface subtends at p over 4 pi, rounds to 1.
bool inside_surface(const Eigen::Matrix3Xd& x, const Triangles& t, const Eigen::Vector3d& p);

}  // namespace lbfea::solid::packing
