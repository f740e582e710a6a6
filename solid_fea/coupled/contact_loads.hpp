// Near-contact forces on the coupled particles (paper 2.5) and the time level they act at (2.19).
// The model is coupling_protocol/contact/near_contact.hpp; this room gives it the particles'
// surfaces and the box's walls, spreads each link's force to the nodes of the two crossed triangles
// as the fluid's link forces are spread (solid.spreading), and steps the particles with it.
//
// (2.19): the force must be the one at t + 1. Explicit use of the gap and approach velocity at t is
// unstable for approaching deformable particles, and solving the fluid and the solid together is
// too costly; so, inside the solid step, with the fluid's loads F^(B) t+1/2 fixed:
//   dF_0 = dF(state at t);  repeat: step from t under F^(B) + dF_k -> trial state at t + 1,
//   dF(trial) is the answer; Aitken-relaxed (coupling_protocol/interface/interface_iteration.hpp,
//   the first correction taken whole: omega_0 = 1, kFirstRelaxation) until |dF(trial) - dF_k| <=
//   contact.tolerance max(|dF(trial)|, A_c), at most contact.max_iterations (A_c = 6 pi mu R U of
//   the smallest particle: the floor where the dashpot's force passes through zero as a pair turns
//   from closing to opening).
// Each iteration is one Newmark step of every particle: K' is factorised once per type, so it is a
// re-solve. A step with no pair within a link at t costs the pair search only (one plain step).
// Velocity scale of A_c: contact.velocity_scale, else the shear rate times the largest particle
// radius (paper: gamma-dot R in shear); a scene with neither is refused at validation.
#pragma once

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "coupling_protocol/interface/interface_iteration.hpp"
#include "solid_fea/coupled/loads.hpp"
#include "solid_fea/coupled/scene.hpp"

namespace lbfea::solid {

/// InputError when [contact] is enabled but no velocity scale can be had for A_c.
void check_contact_case(const coupling::Case& c, const coupling::protocol::FlowScales& flow);

class ContactLoads {
 public:
  ContactLoads(const coupling::Case& c, const CoupledScene& scene,
               const coupling::protocol::FlowScales& flow, LoadSettings spreading);
  bool enabled() const { return model_ && model_->settings().enabled; }

  /// One step of `sys` from its state at t under the fluid's loads plus the near-contact forces
  /// at t + 1 (iterated as above). Without the model: sys.step(fluid).
  void step(ParticleSystem& sys, const std::vector<NodalForces>& fluid, long step);

  /// The near-contact forces of the accepted iterate, spread to the nodes (one per particle).
  const std::vector<NodalForces>& forces() const { return forces_; }
  nlohmann::json report() const;
  /// The summary's figures so far and the last accepted forces into a checkpoint, and back (the
  /// model itself keeps nothing from one step to the next).
  void save(coupling::checkpoint::State& out) const;
  void restore(const coupling::checkpoint::Saved& in);

 private:
  /// The model on the particles of `sys` now, spread to nodal forces (a flat vector, 3 per node).
  std::vector<double> evaluate(const ParticleSystem& sys, long step);
  /// The fluid's loads plus the contact forces (kept in loaded_, whose storage each step reuses).
  const std::vector<NodalForces>& with(const std::vector<NodalForces>& fluid,
                                       std::span<const double> contact);

  const CoupledScene& scene_;
  LoadSettings spreading_;
  std::optional<coupling::contact::NearContact> model_;
  std::vector<double> radius_;
  std::vector<long> offset_;  ///< first entry of each particle in the flat vector
  coupling::protocol::InterfaceIteration iteration_;
  std::vector<NodalForces> forces_;
  // Storage kept between steps (the shapes do not change): the state at t, the loads of an
  // iterate and the contact forces it used.
  ParticleSystem start_;
  std::vector<NodalForces> loaded_;
  std::vector<double> used_;
  // The last evaluation: the surfaces it saw, its answer and its pair count (evaluate returns
  // the answer again for the same surfaces: the next step's first evaluation is the last one).
  std::vector<Eigen::Matrix3Xd> seen_x_, seen_v_;
  std::vector<double> seen_answer_;
  std::int64_t pairs_ = 0;
  // Figures for the summary (one trivially copyable block: a checkpoint saves it whole).
  struct Figures {
    long steps = 0, steps_with_links = 0, iterations = 0, iterations_max = 0, unconverged = 0;
    std::int64_t links_max = 0, contact_links_max = 0;
    double min_gap = 1e300, search_s = 0, solve_s = 0, worst_residual = 0;
  } fig_;
  double tolerance_ = 1e-6, force_scale_ = 0;  ///< convergence: |r| <= tol max(|dF|, A_c)
};

}  // namespace lbfea::solid
