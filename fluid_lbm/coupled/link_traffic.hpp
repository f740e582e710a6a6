// The fluid's answer of a coupling step (paper section 2.4): the momentum-exchange link forces
// (2.13) accumulated over the k = coupling.solid_substeps lattice steps of the step, averaged, and
// written into the Tractions slot, either per link (particle, triangle, barycentric crossing,
// force; the solid spreads them) or, with coupling.traffic = "nodal", spread linearly to the nodes
// here (coupling_protocol/interface/spreading.hpp, the same code the solid uses).
// The k steps of one coupling step see the same links, so the accumulator is indexed by link.
#pragma once

#include <array>
#include <vector>

#include "coupling_protocol/wire/messages.hpp"
#include "fluid_lbm/particle/particle_boundary.hpp"

namespace lbfea::fluid {

class LinkTraffic {
 public:
  /// A new coupling step over `boundary`'s current links.
  void start(const ParticleBoundary& boundary);
  /// After solver.advance(1): adds this step's link forces times 1/k.
  void accumulate(const ParticleBoundary& boundary, const FluidSolver& solver, long k);
  /// Writes the averaged forces into the slot (links, or spread to the nodes of `surfaces`).
  void publish(const ParticleBoundary& boundary, const coupling::protocol::Scene& scene,
               const std::vector<SurfaceState>& surfaces, coupling::protocol::TractionSlot& slot);

 private:
  std::vector<std::array<double, 3>> acc_;  ///< per link, forces summed over the k steps / k
  std::vector<std::size_t> first_;          ///< per particle: its first link's index in acc_
  bool fresh_ = true;                       ///< no step accumulated since start()
};

}  // namespace lbfea::fluid
