// The coupled solid's blow-up checks (a diagnosed stop, exit 3, never a silent NaN):
//  * "volume loss": a membrane's enclosed volume left 1 +- solid.volume_tolerance of its start
//    (the coupling is unstable or the membrane leaks);
//  * "non-finite state": a particle's displacements, velocities, accelerations, pose or momenta
//    are no longer finite (checked every step, in one sweep of the state blocks: the energies
//    would need a sparse product per particle);
//  * "deformation too large": a body-frame displacement beyond solid.max_deformation times the
//    particle's rms radius (the small-deformation model of section 2.2 no longer holds); for a
//    corotational type, whose triangles may turn far from the body frame, an element strain
//    beyond solid.max_strain instead (its linear stiffness no longer holds).
// Each returns the instability instead of throwing it, so the caller decides which state to keep.
#pragma once

#include <optional>
#include <span>

#include "coupling_protocol/errors/errors.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"

namespace lbfea::solid {

struct GuardSettings {
  double volume_tolerance = 0.2;  ///< relative
  double max_deformation = 0.5;   ///< times the particle's rms radius
  double max_strain = 0.5;        ///< corotational types: CorotatedShells::max_strain
};

/// The first membrane in `rows` whose volume left its tolerance.
std::optional<coupling::NumericalInstability> volume_loss(std::span<const ParticleRow> rows,
                                                          const CoupledScene& scene,
                                                          const GuardSettings& g, long step);
/// The first particle whose state is not finite or deformed beyond the model, after `step`.
std::optional<coupling::NumericalInstability> broken_state(const CoupledScene& scene,
                                                           const GuardSettings& g, long step,
                                                           long last_good_step);

}  // namespace lbfea::solid
