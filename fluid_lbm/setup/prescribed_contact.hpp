// Near-contact forces (paper 2.5) in a standalone fluid run with prescribed particles: the model of
// coupling_protocol/contact/near_contact.hpp on the prescribed surfaces. The motion is given, so
// the force of (2.17) is known at t + 1 without the iteration (2.19) a coupled solid needs: after
// the fluid step t -> t + 1 (link forces at t + 1/2) the surfaces are moved to t + 1 and the near-
// contact links evaluated there. The particle's force is then the fluid's plus this one.
// Velocity scale of A_c: contact.velocity_scale, else the largest prescribed speed.
#pragma once

#include <array>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/contact/near_contact.hpp"
#include "fluid_lbm/particle/prescribed_particle.hpp"
#include "fluid_lbm/setup/particle_case.hpp"
#include "fluid_lbm/solver/fluid_solver.hpp"

namespace lbfea::fluid {

class PrescribedContact {
 public:
  PrescribedContact(const coupling::Case& c, const FluidParams& fluid,
                    const std::vector<ParticleSetup>& parts,
                    const std::vector<PrescribedParticle>& moving);
  bool enabled() const { return model_.settings().enabled; }
  /// The near-contact forces at time `t` (the end of the step just taken).
  void evaluate(double t, long step);
  const coupling::contact::Vec& force(std::size_t p) const { return force_[p]; }
  const coupling::contact::ContactSummary& last() const { return model_.summary(); }
  /// The run's near-contact figures: settings, most links, smallest gap, cost per evaluation.
  nlohmann::json report() const;

 private:
  std::vector<PrescribedParticle> moving_;  ///< own copies: their surfaces at t + 1
  std::vector<double> radius_;
  coupling::contact::NearContact model_;
  std::vector<coupling::contact::Vec> force_;
  std::int64_t evaluations_ = 0, links_max_ = 0, contact_links_max_ = 0;
  double min_gap_ = 1e300, seconds_ = 0.0;
};

}  // namespace lbfea::fluid
