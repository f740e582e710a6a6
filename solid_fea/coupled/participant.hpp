// The solid half of a coupled run (paper sections 2.2-2.4), a participant loop over named rooms:
// - scene: the particle types and their placement (scene.hpp);
// - stability advice: the modal time step and the added-mass limits, at start
//   (stability_advice.hpp);
// - loads: the fluid's tractions, spread to the nodes, plus gravity (loads.hpp);
// - near contact: the t + 1 iteration of paper 2.5 around each step (contact_loads.hpp);
// - interface iteration: the iterated scheme's fixed point (coupling_protocol/interface/);
// - shear wrap: a particle that left through a Lees-Edwards face re-enters (shear_wrap.hpp);
// - diagnostics: particles.csv and the summary's averages (particle_diagnostics.hpp);
// - guards: the blow-up checks (state_guards.hpp);
// - verification: the paper's check named by solid.verify (verification.hpp).
// Each coupling step n (every k = coupling.solid_substeps lattice steps) it publishes every
// particle's surface (body frame, node positions and velocities at n, lab frame, lattice units),
// receives the fluid's link forces averaged over n .. n+k-1, and advances one Newmark step of
// dt = k. Surfaces go to HDF5/XDMF at output.interval. Exit 3 (NumericalInstability) on a guard,
// the slow-growth check among them (growth_guard.hpp). It decides the checkpoint steps
// (run.checkpoint_steps / _minutes, the end, an interrupt) and, publishing such a step, saves the
// particle system, the last loads, the diagnostics rows, the near-contact figures and its output
// series (coupling_protocol/checkpoint/); --restart FILE restores them before the handshake.
#pragma once

#include "coupling_protocol/run/run.hpp"

namespace lbfea::solid {

coupling::RunResult run_solid_coupled(coupling::RunContext& ctx);

}  // namespace lbfea::solid
