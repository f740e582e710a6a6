// Where the fluid watches how close the particles come to the walls and to each other. Without the
// near-contact model ([contact], paper 2.5, coupling_protocol/contact/) a surface must stay more
// than one lattice spacing from a wall face; with it, only a surface through a wall stops the run
// here (the solid's model stops on a surface through a wall or another surface too). A particle's
// links must not start on a node another particle claims (see ParticleBoundary: a (node, direction)
// belongs to at most one surface). Either stops the run (NumericalInstability, exit 3) naming the
// particle(s), the gap and what to do.
// Also names the particle nearest to a node, so a fluid check that fires at a node can say which
// particle it is near.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "coupling_protocol/interface/region.hpp"
#include "fluid_lbm/particle/particle_boundary.hpp"
#include "fluid_lbm/solver/fluid_solver.hpp"

namespace lbfea::fluid {

/// NumericalInstability "wall contact" when a surface is within `clearance` of a wall face of the
/// box that the owned `region` touches: one spacing without a near-contact model; with one
/// ([contact] enabled, paper 2.5) 0, i.e. only a surface through the wall stops the run.
/// NumericalInstability "Lees-Edwards face" when a surface spans more than ny - 2 along a sheared
/// axis (it would meet its own image); crossing the faces is allowed.
void check_wall_clearance(const coupling::protocol::Region& region,
                          const std::vector<SurfaceState>& s, long step, double clearance = 1.0);
/// The region of the whole box of `fp` (what a single fluid participant owns).
coupling::protocol::Region whole_box(const FluidParams& fp);

/// The particle whose surface centroid is nearest to `node` (solver frame), and that distance:
/// the nearest image across the periodic and Lees-Edwards faces of `region` (a particle across a
/// periodic face sits, as the solid sends it, a box length away from the node it blew up at).
/// Across a Lees-Edwards face the image's shift along the flow is not applied: the distance is
/// then an estimate.
std::pair<std::size_t, double> nearest_particle(const std::vector<SurfaceState>& s,
                                                const std::array<int, 3>& node,
                                                const coupling::protocol::Region& region);

/// `where` of a fluid check ("node (x,y,z)...") with the nearest particle appended.
std::string with_nearest_particle(const std::string& where, const std::vector<SurfaceState>& s,
                                  const coupling::protocol::Region& region);

}  // namespace lbfea::fluid
