// The gap between the convex hulls of two placed particle meshes, by GJK (Gilbert, Johnson &
// Keerthi 1988) on their vertex sets: the packer's overlap test (packing.hpp).
//
// A particle's surface is a triangle mesh; the convex hull of its vertices contains the surface, so
// the distance between two hulls is a lower bound of the true surface gap (equal for convex shapes;
// a red cell's dimples only make the true gap larger). Every "separated" answer comes with a
// certificate: a unit axis n along which the two vertex sets are apart by at least the gap,
//   min_b n.b - max_a n.a >= gap,
// found either by the cached axis of an earlier call or by GJK's lower bound; anything that cannot
// be certified (overlap, a gap below the request, GJK not converged in its iteration cap) is
// answered "not separated", so the test errs on the safe side only.
//
// Lattice units. Only +, -, *, / and sqrt are used (no libm), and the file is compiled with
// -ffp-contract=off: the same vertices give the same answers, bit for bit, on any IEEE machine.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace lbfea::solid::packing {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// A vertex set in its body frame (structure of arrays, for the support loop).
class VertexSet {
 public:
  VertexSet() = default;
  explicit VertexSet(const std::vector<Vec3>& vertices);
  long size() const { return long(x_.size()); }
  /// max_i d.X_i over the body-frame vertices, and its index.
  double support(const Vec3& d, long* index = nullptr) const;
  Vec3 vertex(long i) const { return {x_[std::size_t(i)], y_[std::size_t(i)], z_[std::size_t(i)]}; }
  double radius() const { return radius_; }  ///< largest |X_i|

 private:
  std::vector<double> x_, y_, z_;
  double radius_ = 0.0;
};

/// A vertex set placed in the lab: x = centre + scale R X.
struct PlacedHull {
  const VertexSet* vertices = nullptr;
  Vec3 centre = Vec3::Zero();
  Mat3 rotation = Mat3::Identity();
  double scale = 1.0;
  /// max over the placed vertices of d.x (d need not be unit).
  double support(const Vec3& d) const;
  Vec3 support_point(const Vec3& d) const;
};

/// Gap of the two hulls along the unit axis n (from a to b): min_b n.b - max_a n.a.
double axis_gap(const PlacedHull& a, const PlacedHull& b, const Vec3& n);

/// True when the hulls are certified at least `gap` apart; `axis` (unit, from a to b) is tried
/// first and, on true, holds the certifying axis.
bool separated(const PlacedHull& a, const PlacedHull& b, double gap, Vec3& axis);

/// GJK run to convergence: a certified lower bound of the hull distance (<= 0 when they touch or
/// overlap) and its axis (unit, from a to b).
double hull_distance(const PlacedHull& a, const PlacedHull& b, Vec3& axis);

}  // namespace lbfea::solid::packing
