// Where the particles of a case start: the explicit list ([[solid.particle]] entries, then the
// rows of solid.particles_csv) and the random populations ([[solid.population]]), packed around
// the explicit ones without overlap (solid_fea/packing/packing.hpp, docs/packing.md).
//
//  [[solid.population]]  type, count or volume_fraction (one of them; a fraction is of the box's
//                        volume nx ny nz, counted with the meshed volume, rounded to a count),
//                        seed, velocity = "flow" (the fluid's undisturbed initial velocity at the
//                        centre and half its vorticity as spin, flow_scales.hpp) or "rest".
//                        Positions uniformly random, orientations uniform on SO(3), then packed.
//  [solid.packing]       min_gap (required clear gap between the surfaces' convex hulls, lattice
//                        units; default 1.5; without [contact] above sqrt 2: a D3Q19 link is up to
//                        sqrt 2 long, and two surfaces closer than that may cut the same link,
//                        which the fluid refuses at step 0 (measured: a packing at gap 1.005
//                        stopped the fluid at once); with [contact] enabled any gap > 0, the
//                        fluid keeping the nearer crossing (main's particle_boundary.cpp)),
//                        wall_gap (default 1.5, at least the placement check's 1: a particle moves
//                        and deforms in the first steps, and the fluid stops when a surface comes
//                        within 1 of a Lees-Edwards face; measured, a cell packed 1.006 from one
//                        reached 0.993 in 18 steps, in a run whose membranes were below the
//                        added-mass limit, rho t < 1.9), max_sweeps, stall_sweeps.
//  solid.particles_csv   header type,x,y,z,rx,ry,rz[,vx,vy,vz], one particle a row, a path relative
//                        to the case file; rx, ry, rz the rotation vector of the body axes (rad),
//                        as [[solid.particle]] rotation; '#' lines and blank lines skipped.
// Walls: the non-periodic faces, Lees-Edwards y faces among them (particle images across them do
// not exist yet): every surface stays wall_gap from them (check_placement demands one lattice
// spacing of explicit particles). The scene's particle order: [[solid.particle]], CSV rows,
// populations in case order. A request that cannot be met is an InputError (exit 2) naming the
// key and what fits.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/interface/region.hpp"
#include "solid_fea/particle/particle_system.hpp"

namespace lbfea::solid {

/// Adds [[solid.population]], [solid.packing] and solid.particles_csv to the schema.
void add_placement_sections(coupling::Schema& schema);

struct PlacedParticle {
  std::string type;
  ParticleInit init;
  std::string source;  ///< "solid.particle[0]", "cells.csv:7", "population 1 (rbc)"
};

/// [[solid.particle]] and the CSV rows, in that order (InputError naming the CSV file and line).
std::vector<PlacedParticle> explicit_particles(const coupling::Case& c);

/// A type's mesh nodes as the particle system places them: centre of mass at the origin, rotation 0
/// (the mesh the solver uses, volume fit included).
Eigen::Matrix3Xd type_nodes(const coupling::CaseTable& type, const coupling::CaseTable& solid,
                            const std::filesystem::path& case_dir);

/// Whether the case asks for packing (a [[solid.population]]).
bool has_populations(const coupling::Case& c);

struct ScenePlacement {
  std::vector<PlacedParticle> particles;
  nlohmann::json packing;  ///< the packing's report (null without populations)
  std::string summary;     ///< one log line
};

/// Every particle of the case in the box (a coupled case: the fluid's whole box), populations
/// packed. InputError on a request that cannot be met.
ScenePlacement place_particles(const coupling::Case& c, const coupling::protocol::Region& box);

}  // namespace lbfea::solid
