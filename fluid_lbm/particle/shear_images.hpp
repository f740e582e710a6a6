// A particle's surface as the fluid sees it between Lees-Edwards faces (paper 2.6): the surface
// itself and, where it comes within a spacing of a y face, its image in the box beyond the other
// face. The box above is displaced by +Delta(t) along x and moves at +U (U = gammadot ny, Delta
// = U t mod nx, boundary/lees_edwards.hpp), the box below by -Delta at -U. So a surface near
// y_high is also seen by the bottom layers as the copy at (x - Delta, y - ny, z) moving at
// v - U e_x, and one near y_low by the top layers as (x + Delta, y + ny, z) at v + U e_x.
//
// The copies are put together into one surface (the real one first, then each image, triangles
// renumbered by a multiple of the real count), which the link finder and the enclosed-node cast
// treat like any other: the lattice's y axis is then not periodic but sheared (LatticeExtent), so
// each copy gives only the links and nodes on its side of the face, and a link that leaves the box
// through the face keeps its start. A link's triangle t of the union is triangle t % T of the real
// surface: forces go to the particle itself. Which copy the solid calls real (it moves a particle
// whose centre has left the box to the other side, with the same shift) does not change the union,
// so the links do not jump when it does.
//
// Without Lees-Edwards faces, or for a surface a spacing clear of both faces, `seen` is the surface
// itself (no copy).
#pragma once

#include <cstdint>
#include <vector>

#include "fluid_lbm/particle/surface_state.hpp"

namespace lbfea::fluid {

class ShearImages {
 public:
  ShearImages() = default;  ///< no Lees-Edwards faces: seen() is the surface itself
  /// `velocity`: U, the x velocity of the image above relative to the box; `offset_velocity`:
  /// the rate of its x offset (U, or 0 when the faces hold it, faces.hpp); `nx`, `ny`: the box.
  ShearImages(double velocity, double offset_velocity, int nx, int ny)
      : active_(true), velocity_(velocity), offset_velocity_(offset_velocity), nx_(nx), ny_(ny) {}

  /// The surface and its images at lattice time t (the time of the collision the links act in).
  /// The result views this object's storage (valid until the next call) or `s` itself.
  SurfaceState seen(const SurfaceState& s, long t);
  /// How many copies the last seen() gave (1: the surface alone).
  int copies() const { return copies_; }

  /// A copy is added when the surface comes this close to a face (solver frame): a link reaches
  /// one spacing beyond its node, and the top layer's nodes sit half a spacing inside the face.
  static constexpr double kReach = 1.0;

 private:
  bool active_ = false;
  double velocity_ = 0.0, offset_velocity_ = 0.0;
  int nx_ = 0, ny_ = 0;
  int copies_ = 1;
  std::vector<double> xyz_, v_;
  std::vector<std::int32_t> triangles_;
};

}  // namespace lbfea::fluid
