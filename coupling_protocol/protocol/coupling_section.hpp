// The [coupling] section of a case: how the fluid and the solid are coupled (sub-cycling k of the
// paper's section 2.2, the traffic mode, timeouts, checkpoints) and, in [coupling.synthetic], the
// sizes of a synthetic scene whose deterministic payloads stand in for the physics until the
// solvers fill them in. Validated by the orchestrator and by both solvers (same keys, same
// defaults), so all three agree on the scene; scene_hash() is what the handshake compares.
#pragma once

#include <cstdint>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/protocol/messages.hpp"

namespace lbfea::coupling::protocol {

struct SyntheticScene {
  std::int64_t particles = 2;
  std::int64_t nodes_per_particle = 12;
  std::int64_t triangles_per_particle = 20;  ///< 2 n - 4, a closed surface
  std::int64_t links_per_particle = 40;
  std::int64_t fluid_cells = 64;             ///< size of the stand-in fluid state
  std::int64_t seed = 1;
};

struct CouplingConfig {
  std::int64_t substeps = 1;           ///< k: the solid advances once every k fluid steps
  Traffic traffic = Traffic::Links;
  double timeout_s = 30.0;
  std::int64_t checkpoint_interval = 0;  ///< steps; 0 = only at the end and on request
  std::int64_t max_links = 0;          ///< links one Tractions message may carry; 0 = 2 x the scene's
  double slot_mib = 0.0;               ///< size of each message slot; 0 = computed from the synthetic scene
  bool synthetic = false;
  SyntheticScene scene;
};

/// Adds [coupling] and [coupling.synthetic] (both optional) to a solver's or the orchestrator's schema.
void add_coupling_section(Schema& schema);
/// The coupling settings of a case (defaults when it has no [coupling]).
CouplingConfig read_coupling(const Case& c);
/// Cross-key checks (run.steps and checkpoint_interval multiples of solid_substeps); InputError.
void check_coupling(const Case& c);
/// Identifies what both solvers must agree on (traffic, k, scene sizes, seed).
std::uint64_t scene_hash(const CouplingConfig& cfg);
/// The particle table of the synthetic scene (strip triangulation, deterministic).
Scene synthetic_scene(const CouplingConfig& cfg);

}  // namespace lbfea::coupling::protocol
