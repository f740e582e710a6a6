// The loads on the coupled particles each coupling step (paper section 2.4): the fluid's tractions
// in, refused when not finite; link forces spread to the FE nodes (solid.spreading: linear, or the
// Gaussian of (2.15) with solid.sigma_f; nodal traffic arrives spread linearly by the fluid); and
// solid.gravity on the particles less the fluid they displace (rho_f = 1):
//   FE particle:    m_i g per node (the centre of mass), less V / m of it for a solid one;
//   rigid particle: (m - V) g at the centre of volume, which for a uniform body is its centre of
//                   mass: spread with weights w_i (sum 1, sum w_i (x_i - c) = 0) so that the load
//                   has no torque about the centre whatever the mesh (a Gmsh mesh's node centroid
//                   is not its volume centroid; equal shares would turn it).
// This is where near-contact forces (section 2.5) will be added.
// Forces are lab-frame, lattice units, the force BY the fluid ON the particle.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/interface/spreading.hpp"
#include "coupling_protocol/wire/messages.hpp"
#include "solid_fea/coupled/scene.hpp"

namespace lbfea::solid {

struct LoadSettings {
  coupling::protocol::Spreading spreading = coupling::protocol::Spreading::Linear;
  double sigma_f = 1.0;
  Vec3 gravity = Vec3::Zero();
};

/// LoadSettings from [solid] (spreading, sigma_f, gravity).
LoadSettings read_load_settings(const coupling::CaseTable& solid);

/// Weights w_i over the nodes x (sum 1, first moment about c zero): a force spread with them acts
/// at c with no torque. Least-norm among w_i = a + b . (x_i - c).
std::vector<double> centred_weights(const Eigen::Matrix3Xd& x, const Vec3& c);

/// Per-particle nodal forces into a checkpoint under `name` (.columns, .values), and back into
/// `forces` (sized to the case's particles; InputError naming the file when they do not match).
void save_nodal_forces(coupling::checkpoint::State& out, const std::string& name,
                       const std::vector<NodalForces>& forces);
void restore_nodal_forces(const coupling::checkpoint::Saved& in, const std::string& name,
                          std::vector<NodalForces>& forces);

class Loads {
 public:
  Loads(const CoupledScene& scene, LoadSettings settings);

  /// This step's loads from the fluid's message, on the surfaces `xs` the fluid saw; throws
  /// NumericalInstability "non-finite tractions" (naming the particle) before using any of it.
  void take(const coupling::protocol::TractionView& tractions, long step,
            const std::vector<Eigen::Matrix3Xd>& xs);

  const std::vector<NodalForces>& forces() const { return forces_; }
  /// Particle p's links of this step (links traffic; empty with nodal traffic).
  std::span<const coupling::protocol::Link> links(long p) const { return links_[std::size_t(p)]; }
  coupling::protocol::Traffic traffic() const { return traffic_; }
  /// The last step's nodal loads into a checkpoint, and back: a run restarted at its last step
  /// writes the surfaces with them (the links of a step are not kept: each step brings its own).
  void save(coupling::checkpoint::State& out) const;
  void restore(const coupling::checkpoint::Saved& in);

 private:
  void add_gravity(long p, const Eigen::Matrix3Xd& x, NodalForces& f) const;

  const CoupledScene& scene_;
  LoadSettings settings_;
  std::vector<NodalForces> forces_;
  std::vector<std::vector<coupling::protocol::Link>> links_;
  coupling::protocol::Traffic traffic_ = coupling::protocol::Traffic::Links;
};

}  // namespace lbfea::solid
