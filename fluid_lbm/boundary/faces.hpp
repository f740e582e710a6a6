// Box-face boundary conditions as sparse lists of link updates, processed beside the dense bulk
// kernel so that faces never slow it down.
//
// Each face of the box is periodic, a no-slip wall (halfway bounce-back: the wall lies on the face,
// half a spacing outside the last node), or a moving wall, whose bounce-back carries the
// moving-wall term of the paper's (2.14) with beta = 3 w_i and rho taken as the reference density
// 1:
//   f_i(x, t+1) = f*_i'(x, t) + 6 w_i (c_i . u_wall),   c_i pointing from the wall into the fluid.
// Wall velocities must be tangential to their face (a box wall does not move through the fluid);
// then the moving-wall terms of every node sum to zero and mass is conserved exactly. A link that
// leaves through an edge or corner bounces back if any face it crosses is a wall, and then carries
// the sum of the crossed walls' velocities (which keeps that zero sum at edges and corners).
//
// Every boundary rule is a copy `dst = src + add` between population slots; the AA pattern needs
// one list after the even half-step (fill the ghost slots the odd half-step reads) and one after
// the odd half-step (fill the node slots the next even half-step reads). Later additions — particle
// links found by ray casting (section 2.3), Lees-Edwards shear-periodic faces (section 2.6) — are
// further lists of the same kind (or weighted variants) applied at the same two points.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fluid_lbm/lattice/grid.hpp"

namespace lbfea::fluid {

enum class FaceKind { Periodic, Wall, MovingWall, LeesEdwards };
enum class LeesEdwardsInterpolation { Cubic, Linear };

struct Face {
  FaceKind kind = FaceKind::Periodic;
  std::array<double, 3> velocity{0.0, 0.0, 0.0};  ///< lattice units; moving walls only
};

/// The six faces, indexed by 2 * axis + side (side 0 = low, 1 = high). Lees-Edwards faces
/// (boundary/lees_edwards.hpp) come as the pair of y faces, with x and z periodic.
struct BoxFaces {
  std::array<Face, 6> face{};
  /// Lees-Edwards: U = gammadot L2, the x-velocity of the image above relative to the box.
  double lees_edwards_velocity = 0.0;
  /// Lees-Edwards: the offset Delta stays 0 while the faces keep the velocity jump U
  /// (fluid.lees_edwards_offset = "held"): the instantaneous flow of a configuration that is not
  /// advected, as the cubic array of Fig. 11. False: Delta = U t (paper 2.6).
  bool lees_edwards_offset_held = false;
  /// The rate at which Delta grows: U, or 0 when held.
  double lees_edwards_offset_velocity() const {
    return lees_edwards_offset_held ? 0.0 : lees_edwards_velocity;
  }
  LeesEdwardsInterpolation lees_edwards_interpolation = LeesEdwardsInterpolation::Cubic;
  bool lees_edwards() const { return at(1, 0).kind == FaceKind::LeesEdwards; }
  Face& at(int axis, int side) { return face[2 * axis + side]; }
  const Face& at(int axis, int side) const { return face[2 * axis + side]; }
  bool periodic(int axis) const { return at(axis, 0).kind == FaceKind::Periodic; }
  static const char* name(int axis, int side);  ///< "x_low", ..., "z_high"
};

/// One link update: population slot dst (direction * stride + node) = slot src + add.
template <class T>
struct LinkCopy {
  std::int64_t dst, src;
  T add;
};

template <class T>
struct BoundaryLinks {
  std::vector<LinkCopy<T>> after_even;  ///< fills ghost slots before the odd half-step
  std::vector<LinkCopy<T>> after_odd;   ///< fills node slots before the next even half-step
};

/// The link lists of the six faces. Precondition: a periodic axis is periodic on both sides, and
/// wall velocities are tangential (checked by the case validator; asserted here). Populations that
/// cross a Lees-Edwards face get no link here (LeesEdwardsFaces fills them, edges included).
template <class T>
BoundaryLinks<T> build_face_links(const Grid& g, const BoxFaces& faces, std::int64_t stride);

}  // namespace lbfea::fluid
