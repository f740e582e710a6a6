// The coupled solid's scene: the particle types of [[solid.type]] and the particles placed by
// [[solid.particle]], solid.particles_csv and the packed [[solid.population]]s (placement.hpp), as
// the solid steps them (a ParticleSystem) and as the fluid learns them (the protocol's particle
// table, proto::Scene).
//
// Per particle the scene keeps what the coupling needs beyond the ParticleSystem (Body): how the
// fluid treats it (a shell is a membrane with fluid on both sides, a tetrahedral or rigid particle
// a solid whose inside is not fluid; an oscillator's plate is an open membrane), its surface
// triangles as int32, and its start volume and mean radius (buoyancy, volume checks, diagnostics).
// A shell's Young's modulus follows solid.capillary_number when it is set:
//   Ca_G = mu gammadot a / G_s,  G_s = E t / (2 (1 + nu))  (paper 3.2), thickness kept.
// Lattice units; the fluid's frame (node i at i + 1/2).
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/particle/particle_system.hpp"

namespace lbfea::solid {

/// One particle as the coupling sees it.
struct Body {
  int type = 0;
  bool membrane = false;         ///< fluid on both sides (shell, oscillator plate)
  bool closed = true;            ///< false: an oscillator's plate (no volume, shape or stresslet)
  bool displaces_fluid = false;  ///< solid / rigid: the enclosed volume is not fluid (buoyancy)
  std::vector<std::int32_t> triangles;
  double volume0 = 0, mean_radius0 = 0;
};

struct CoupledScene {
  std::vector<TypeDescription> types;
  ParticleSystem system;
  std::vector<Body> bodies;
  coupling::protocol::Scene table;  ///< what the handshake announces
  nlohmann::json packing;           ///< the populations' packing report (null without one)

  long size() const { return system.size(); }
  /// Mass of particle p (FE: the lumped total; rigid: the body's).
  double mass(long p) const;
  /// Node positions of every particle (lab frame), the surfaces the fluid sees this step.
  std::vector<Eigen::Matrix3Xd> positions() const;
};

/// Builds the types and places the particles whose centres `owned` holds (a single solid owns the
/// whole box, flow.whole_box(): every particle).
CoupledScene build_scene(const coupling::Case& c, const coupling::protocol::CouplingConfig& cfg,
                         const coupling::protocol::FlowScales& flow, coupling::Log& log,
                         const coupling::protocol::Region& owned);

/// Young's modulus a shell type gets from solid.capillary_number (0: as given in the type).
double shell_modulus_for_capillary_number(const coupling::CaseTable& type, double capillary_number,
                                          const coupling::protocol::FlowScales& flow);

/// Mean distance of the nodes from c.
double mean_radius(const Eigen::Matrix3Xd& x, const Vec3& c);

/// Validation of the placement from the case alone (before anything runs): every explicit
/// particle's ([[solid.particle]], CSV row) bounding box must lie inside the box, more than one
/// lattice spacing from each wall, and fit a periodic box (smaller than it); populations must pack
/// (placement.hpp, which runs the packing). InputError naming the particle, its key and what fits.
void check_placement(const coupling::Case& c, const coupling::protocol::Region& box);

}  // namespace lbfea::solid
