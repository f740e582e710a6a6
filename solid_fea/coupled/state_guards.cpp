#include "solid_fea/coupled/state_guards.hpp"

#include <cmath>
#include <string>

namespace lbfea::solid {

using coupling::NumericalInstability;

std::optional<NumericalInstability> volume_loss(std::span<const ParticleRow> rows,
                                                const CoupledScene& scene, const GuardSettings& g,
                                                long step) {
  for (const ParticleRow& r : rows) {
    const Body& b = scene.bodies[std::size_t(r.particle)];
    if (!b.membrane || !b.closed) continue;
    const double change = r.volume / b.volume0 - 1.0;
    if (std::abs(change) > g.volume_tolerance)
      return NumericalInstability(
          "volume loss", step, "particle " + std::to_string(r.particle),
          "the membrane's enclosed volume changed by " + std::to_string(100.0 * change) +
              " % (solid.volume_tolerance = " + std::to_string(100.0 * g.volume_tolerance) +
              " %); the coupling is unstable or the membrane leaks: see particles.csv and "
              "the last surfaces");
  }
  return std::nullopt;
}

std::optional<NumericalInstability> broken_state(const CoupledScene& scene, const GuardSettings& g,
                                                 long step, long last_good_step) {
  const ParticleSystem& sys = scene.system;
  const std::vector<ParticleSystem::StateCheck> checks = sys.check_state();
  for (long q = 0; q < sys.size(); ++q) {
    const ParticleSystem::StateCheck& k = checks[std::size_t(q)];
    if (!k.finite)
      return NumericalInstability(
          "non-finite state", step, "particle " + std::to_string(q),
          "the solid state is no longer finite; last good state written for step " +
              std::to_string(last_good_step));
    if (k.max_element_strain >= 0) {
      if (k.max_element_strain > g.max_strain)
        return NumericalInstability(
            "deformation too large", step, "particle " + std::to_string(q),
            "an element strain of " + std::to_string(k.max_element_strain) +
                " exceeds solid.max_strain = " + std::to_string(g.max_strain) +
                ": the corotated shell's linear stiffness no longer holds, or the coupling is "
                "unstable; last good state written");
      continue;
    }
    const double size = sys.fe_type(q) ? sys.fe_type(q)->frame_fit().rms_radius() : 1.0;
    if (k.max_displacement > g.max_deformation * size)
      return NumericalInstability(
          "deformation too large", step, "particle " + std::to_string(q),
          "a body-frame displacement exceeds solid.max_deformation times the particle's "
          "size: the small-deformation model of section 2.2 no longer holds, or the coupling "
          "is unstable; last good state written");
  }
  return std::nullopt;
}

}  // namespace lbfea::solid
