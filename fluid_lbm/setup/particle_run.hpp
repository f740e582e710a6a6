// A standalone fluid run with [[fluid.particle]] entries: each step, move the prescribed surfaces,
// update the particle links (particle/particle_boundary.hpp), advance one step, and record each
// particle's force and torque (the sum of its link forces (2.13), by the fluid on the particle).
// summary.json metrics: per particle the last and the window-mean force and torque, links,
// enclosed nodes, mesh volume / area / edge, and a force history sampled every check_interval;
// the mass bookkeeping of refilled / covered nodes; for analytic = "periodic_sphere_drag" the
// drag factor K against Hasimoto / Sangani & Acrivos (analytic/sphere_drag.hpp).
// Particle meshes are written beside the fields (particles_<step>.h5, particles.xmf).
#pragma once

#include "coupling_protocol/run/run.hpp"

namespace lbfea::fluid {

coupling::RunResult run_fluid_particles(coupling::RunContext& ctx);

}  // namespace lbfea::fluid
