// The [[fluid.particle]] entries of a case: particles with a prescribed motion in a standalone
// fluid run (in a coupled run the solid supplies the surfaces instead). Keys, lattice units, in the
// solver's frame (node i at i + 1/2, box faces at 0 and n):
//   kind = "solid" | "membrane"      solid: enclosed nodes are not fluid; membrane: fluid inside
//   shape = "sphere", radius, mesh_level (icosphere subdivisions: 20 * 4^level triangles) or
//   mesh_frequency (a geodesic sphere, 20 n^2 triangles: any l_FEA), fit_volume (scale the mesh
//   to enclose the sphere's volume)
//   centre = [x, y, z]
//   motion = "fixed" | "prescribed", velocity = [..], angular_velocity = [..] (prescribed only)
//   interior_tau      membranes: relaxation time inside (0 = the fluid's tau)
//   interior_density  membranes: initial density inside (paper 3.1 inflates this way)
// and in [fluid]: analytic = "periodic_sphere_drag" (one solid sphere in a periodic box driven by
// body_force: K(phi) of Hasimoto / Sangani & Acrivos), force_average_steps (the window the
// reported mean force and velocity are averaged over; 0 = the last tenth of the run).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "coupling_protocol/case/case_file.hpp"
#include "fluid_lbm/particle/particle_boundary.hpp"

namespace lbfea::fluid {

struct ParticleSetup {
  ParticleSpec spec;
  double radius = 5.0;
  int mesh_level = 3;
  int mesh_frequency = 0;   ///< > 0: a geodesic sphere of this frequency instead of the icosphere
  bool fit_volume = false;  ///< scale the mesh to enclose 4/3 pi R^3
  std::array<double, 3> centre{0.0, 0.0, 0.0};
  bool prescribed = false;
  std::array<double, 3> velocity{0.0, 0.0, 0.0}, angular_velocity{0.0, 0.0, 0.0};
  double interior_density = 1.0;
};

void add_particle_schema(coupling::Schema& schema);
void check_particle_case(const coupling::Case& c);
std::vector<ParticleSetup> read_particles(const coupling::Case& c);

}  // namespace lbfea::fluid
