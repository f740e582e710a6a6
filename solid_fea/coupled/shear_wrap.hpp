// Particles leaving the box through a Lees-Edwards face re-enter from the other side (paper 2.6).
// The box above y = ny is the box itself displaced by +Delta(t) along x and moving at +U
// (U = gammadot ny, Delta = U t mod nx, coupling_protocol/interface/flow_scales.hpp), the box
// below by -Delta at -U. A particle whose centre of mass has passed y = ny is therefore the same
// as the particle at (x - Delta, y - ny, z) moving U slower, and that is where it is moved (and
// back up for y < 0). The fluid sees every surface near a face with its image beyond the other face
// (fluid_lbm/particle/shear_images.hpp) at the same Delta, so the union of copies it cuts links
// with is the same before and after the move: the forces do not jump. The deformation, rotation
// and angular momentum about the centre are untouched (ParticleSystem::translate).
#pragma once

#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/particle/particle_system.hpp"

namespace lbfea::solid {

class ShearWrap {
 public:
  explicit ShearWrap(const coupling::protocol::FlowScales& flow);
  bool active() const { return active_; }
  /// After the step that reached lattice time t: moves every particle whose centre has left
  /// [0, ny) along y to the other side. Returns how many moved.
  long apply(ParticleSystem& system, long t);
  long crossings() const { return crossings_; }            ///< moves so far
  void resume(long crossings) { crossings_ = crossings; }  ///< from a checkpoint

 private:
  bool active_ = false;
  double velocity_ = 0.0;         ///< U
  double offset_velocity_ = 0.0;  ///< the rate of Delta: U, or 0 when the faces hold it
  long nx_ = 0, ny_ = 0;
  long crossings_ = 0;
};

}  // namespace lbfea::solid
