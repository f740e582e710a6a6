// Particles seen from the fluid: each step, from every particle's surface (node positions and
// velocities, triangles), the lattice links it cuts (section 2.3, link/link_finder.hpp), the
// moving-boundary bounce-back (2.14) on them with u_b interpolated at the crossing from the
// triangle's nodal velocities (barycentric, i.e. linear, as the paper says), and afterwards the
// link forces (2.13) summed per particle or spread to the surface nodes (section 2.4, 2.15).
//
// Two kinds of particle:
//  * Solid (the ALD method, Aidun, Lu & Ding 1998, paper section 2.1): nodes the surface encloses
//    are not fluid. They stay in the dense kernel (masking it would slow every other node) but are
//    cut off from the fluid by the links and excluded from diagnostics
//    (FluidSolver::set_node_mask). When the particle moves, a node it covers leaves the fluid with
//    its mass (`mass_removed`); a node it uncovers is refilled with the equilibrium at the mean
//    density of its fluid neighbours and the velocity of the nearest surface node (`mass_added`).
//    Links start only at fluid nodes.
//  * Membrane (a capsule, paper sections 3.1-3.2, 4): fluid on both sides; both links of a lattice
//    link across the membrane bounce back, each from its own side. Each node's inside flag is kept
//    current as the membrane moves; an interior relaxation time (viscosity contrast, e.g. 6 cP
//    haemoglobin in 1.2 cP plasma) goes through FluidSolver's per-node tau, updated only at the
//    nodes that change side. Nodes that change side keep their populations.
//
// Sign convention: every force here is the force BY the fluid ON the particle (momentum given to
// the surface); per link F = c_i m, m = (f*_i - w_i) + (f_i' - w_i) (FluidSolver::link_momentum),
// i.e. (2.13) 2 c_i [f*_i - 3 w_i rho0 c_i.u_b] less the reference-pressure part 2 w_i c_i, which
// sums to zero over the closed surface (see solver/fluid_solver.hpp); acting at the crossing point
// r + q c_i, at t + 1/2.
//
// Coordinates: the solver's frame, node (i, j, k) at (i + 1/2, j + 1/2, k + 1/2), box faces at
// 0 and n, lattice units. Surfaces may straddle periodic faces (unwrapped coordinates) and
// Lees-Edwards faces (seen with their images beyond the other face, shear_images.hpp; a link
// through such a face keeps its start, and its moving-wall term is not booked as mass, see
// correct_shear_face_mass).
// Two particles: a lattice link (node, direction) belongs to at most one surface and a node to at
// most one inside (nor passes from one inside to the other in one update). Without the near-contact
// model two surfaces closer than a lattice spacing along a lattice line through a fluid node (the
// link-wise gap of section 2.5), or closer than that, stop the run with a NumericalInstability
// naming both ("particles too close", "particle overlap"). With it ([contact],
// allow_close_surfaces) only overlaps stop the run, and a link two surfaces cut bounces back from
// the nearer crossing. Only pairs whose bounding boxes come within a link length are compared, so a
// scene of separated particles pays for the box test alone. Limits: one step per update (links
// follow the surface each step); the reference density rho0 = 1 in the (2.14) term; a solid
// particle must stay more than one spacing from a wall face (its links must end on the lattice).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/interface/spreading.hpp"
#include "coupling_protocol/wire/messages.hpp"
#include "fluid_lbm/link/link_finder.hpp"
#include "fluid_lbm/link/link_tracker.hpp"
#include "fluid_lbm/particle/shear_images.hpp"
#include "fluid_lbm/particle/surface_state.hpp"
#include "fluid_lbm/solver/fluid_solver.hpp"

namespace lbfea::fluid {

enum class ParticleKind { Solid, Membrane };

/// What the fluid needs to know of a particle beyond its surface.
struct ParticleSpec {
  ParticleKind kind = ParticleKind::Solid;
  double interior_tau = 0.0;  ///< membranes: relaxation time inside; 0 = the exterior tau
};

/// Force and torque by the fluid on one particle during the last step.
struct ParticleLoad {
  std::array<double, 3> force{0.0, 0.0, 0.0};
  std::array<double, 3> torque{0.0, 0.0, 0.0};  ///< about the point given to load()
  double normal =
      0.0;  ///< sum of F . (x - about) / |x - about|: outward force on a sphere about its centre
  std::int64_t links = 0;
};

/// What one update changed.
struct BoundaryUpdate {
  std::int64_t links = 0;
  std::int64_t covered = 0,
               uncovered = 0;  ///< solid particles: nodes that left / rejoined the fluid
  std::int64_t switched = 0;   ///< membranes: nodes that changed side
  std::int64_t unmatched =
      0;  ///< fluid-to-solid links the ray cast missed (degenerate grazing), added
  std::int64_t grazing = 0;  ///< membranes: lattice links crossing twice, both ends given one u_b
  double mass_added = 0.0, mass_removed = 0.0;
  std::int64_t shared = 0;  ///< near contact: links two surfaces cut, given to the nearer crossing
  std::int64_t searches = 0;  ///< surfaces whose link list was rebuilt (LinkTracker) this update
};

/// How link forces are spread to the surface nodes (section 2.4): the protocol's, so the fluid and
/// the solid spread identically (coupling_protocol/interface/spreading.hpp).
using coupling::protocol::Spreading;

/// The momentum-exchange force (2.13) of one cut link on the particle, times `scale`: c_i m, with m
/// the link's momentum bracket of the last step (FluidSolver::link_momentum; see the sign
/// convention above). The one place (2.13) is evaluated: loads, link traffic and output use it.
std::array<double, 3> link_force(int dir, double momentum, double scale = 1.0);

/// Wall time of update()'s stages, summed over the updates (seconds; bench-suspension's link
/// breakdown).
struct UpdateSeconds {
  double enclose =
      0.0;              ///< nodes each surface encloses, overlap check, solid masks, membrane flags
  double refill = 0.0;  ///< nodes solid particles uncovered
  double find = 0.0;    ///< the cut links of every surface (LinkTracker), u_b, their mass rate
  double settle = 0.0;  ///< links two surfaces share (settle_close_links)
  double install = 0.0;  ///< their installation in the solver
  UpdateSeconds& operator+=(const UpdateSeconds& o) {
    enclose += o.enclose;
    refill += o.refill;
    find += o.find;
    settle += o.settle;
    install += o.install;
    return *this;
  }
  UpdateSeconds operator-(const UpdateSeconds& o) const {
    return {enclose - o.enclose, refill - o.refill, find - o.find, settle - o.settle,
            install - o.install};
  }
};

class ParticleBoundary {
 public:
  ParticleBoundary(const FluidParams& fluid, std::vector<ParticleSpec> particles);

  /// Finds the links of every surface (in the order of the specs), refills / removes nodes of
  /// solid particles that moved, keeps membrane inside flags and interior tau current, and installs
  /// the links in the solver. The first call sets up the geometry (no mass is counted then).
  BoundaryUpdate update(FluidSolver& solver, const std::vector<SurfaceState>& surfaces);

  /// After solver.advance(1): force and torque (about `about`) on particle p.
  ParticleLoad load(const FluidSolver& solver, std::size_t p,
                    const std::array<double, 3>& about) const;
  /// After solver.advance(1): the link forces of particle p spread to the nodes of its surface
  /// (the one given to the last update; 3 per node). The total force is kept (to round-off):
  /// each link's weights sum to one.
  void nodal_forces(const FluidSolver& solver, std::size_t p, const SurfaceState& surface,
                    Spreading how, double sigma_f, std::vector<double>& out) const;
  /// After solver.advance(1): particle p's link forces as protocol links (triangle, barycentric
  /// crossing, force), appended to `out` with `particle` as their particle id; `scale` multiplies
  /// the force (1/k when k steps are accumulated into one message).
  void append_links(const FluidSolver& solver, std::size_t p, std::uint32_t particle, double scale,
                    std::vector<coupling::protocol::Link>& out) const;
  /// Adds particle p's link forces of the last step, times `scale`, to `acc` (one per link, in the
  /// order of cuts(p)): the k steps of one coupling step see the same links. `first`: the first of
  /// the k, whose sum starts from zero (acc's old contents are ignored).
  void accumulate_link_forces(const FluidSolver& solver, std::size_t p, double scale,
                              std::span<std::array<double, 3>> acc, bool first = false) const;

  /// With a near-contact model ([contact] enabled, paper 2.5) two surfaces may come closer than a
  /// lattice spacing: the "particles too close" stop is then off (a shared link and shared
  /// enclosed nodes still stop the run: those are overlaps). Before the first update (the
  /// shared-link tables it sets up depend on it).
  void allow_close_surfaces(bool allow) {
    if (initialised_ && allow != allow_close_)
      throw std::logic_error("particle boundary: allow_close_surfaces after the first update");
    allow_close_ = allow;
  }

  std::size_t particle_count() const { return specs_.size(); }
  /// Nodes not fluid (inside a solid particle), one byte per node, x fastest.
  const std::vector<std::uint8_t>& solid_mask() const { return mask_; }
  /// Nodes enclosed by particle p's surface (sorted interior indices), as of the last update.
  const std::vector<std::int64_t>& enclosed(std::size_t p) const { return state_[p].inside; }
  /// Particle p's links as of the last update (the solver's link list holds them in this order).
  std::span<const LinkCut> cuts(std::size_t p) const;
  const UpdateSeconds& update_seconds() const { return seconds_; }  ///< all updates so far
  double mass_added() const { return mass_added_; }                 ///< since the first update
  double mass_removed() const { return mass_removed_; }             ///< since the first update
  /// Call after each solver step: adds the mass the installed links' moving-wall terms (2.14)
  /// gave the fluid, sum over links of -6 w_i c_i . u_b. Over a closed surface whose every lattice
  /// line has an entry and an exit link this is zero for a rigid motion; a lattice line that
  /// crosses two surfaces with no fluid node between them (a gap below a link, paper 2.5) has one
  /// link into each, and the pair then pumps mass.
  void stepped() { mass_links_ += link_mass_rate_; }
  double mass_by_links() const { return mass_links_; }  ///< since the first update
  /// Between Lees-Edwards faces, a surface across a face: the faces interpolate the populations
  /// that cross at a non-integer offset, and next to the surface the stencil takes some from its
  /// other side, so the fluid's mass drifts off the books (measured: 2.7e-6 of the mass in 3000
  /// steps of a capsule straddling the face, ShearImages tests and docs/formulas.md). Given the
  /// fluid's mass now (diagnose()), when a link has crossed a face since the last call, adds the
  /// difference from expected_mass(initial) back to the fluid, spread evenly over its nodes
  /// (FluidSolver::add_density), and returns it; otherwise returns 0 and changes nothing (a
  /// drift with no link through a face is a fault, for the mass check to report).
  double correct_shear_face_mass(FluidSolver& solver, double mass, double initial);
  double mass_corrected() const { return mass_corrected_; }  ///< the sum of the corrections
  /// The fluid mass the bookkeeping expects: initial + refilled - covered + moved by the links.
  double expected_mass(double initial) const {
    return initial + mass_added_ - mass_removed_ + mass_links_;
  }

  /// What the next update starts from (the insides, the solid mask and the mass books; not the
  /// links, which it finds again) into a checkpoint, and back into a boundary built for the same
  /// particles.
  void save(coupling::checkpoint::State& out) const;
  void restore(const coupling::checkpoint::Saved& in);

 private:
  /// A link flagged for settle_close_links: its node, index in the particle's links, direction
  /// and crossing.
  struct Flag {
    std::int64_t node;
    std::size_t index;
    int dir;
    double q;
  };
  /// Per particle: what the next update starts from, and this update's links.
  struct State {
    std::vector<std::int64_t> inside;  ///< sorted
    LinkTracker tracker;               ///< the surface's cut links, step after step
    std::vector<double> shifted;       ///< the surface in the link finder's frame (node at i)
    std::vector<LinkCut> cuts;         ///< sorted by (node, dir)
    std::vector<MovingLink> links;
    std::vector<double> xyz;  ///< the surface the links were found on (solver frame)
    std::vector<std::int32_t> triangles;
    std::size_t offset = 0;  ///< first link's index in the solver's list (link_momentum)
    /// Between Lees-Edwards faces: the surface with its images (shear_images.hpp); the links'
    /// triangles are the real surface's.
    ShearImages images;
    // This update's work (kept to reuse the storage).
    std::vector<std::int64_t> enclosed, added, gone;
    std::vector<std::int32_t> kept;
    BoundaryUpdate u;
    double mass_rate = 0.0;     ///< of its links' moving-wall terms (link_mass_rate)
    bool crossed_face = false;  ///< one of its links goes through a Lees-Edwards face
    /// The lattice links (node * 19 + direction) its tracker's list held when counted in listed_,
    /// and the tracker's rebuild count then.
    std::vector<std::uint32_t> listed;
    std::int64_t listed_at = 0;
    std::vector<std::uint32_t> replaced;  ///< list_candidates: the list just replaced
    bool relisted = false;                ///< list_candidates: its list was counted anew
    /// Nodes whose every link (of any particle) is judged: those of links no list holds (a solid's
    /// links the cast missed).
    std::vector<std::int64_t> judge_all;
    /// This update's links whose lattice link another particle's list may hold too
    /// (shared_candidate), flagged as they are made.
    std::vector<Flag> flagged;
  };
  /// Whether another particle's link list may hold this link's lattice link (two lists hold it:
  /// twice_), or, without the near-contact model, the opposite one (a link-wise gap to judge:
  /// once_). The counts include the particle's own list, so this flags a superset.
  bool shared_candidate(const LinkCut& cut) const;
  /// Counts in listed_ the lists rebuilt since the last call (the old list's links out, the new
  /// one's in); particles in parallel.
  void list_candidates();
  /// Particle p's mass rate and face crossing from its links (st.mass_rate, st.crossed_face).
  void link_mass_rate(State& st) const;
  /// One link's moving-wall mass per step, -6 w_i c_i . u_b (0 through a Lees-Edwards face).
  double mass_term(const MovingLink& l) const;
  /// Finds, filters and installs particle p's links (section 2.3 rules below); thread-safe for
  /// distinct p once the masks are current.
  void find_links(std::size_t p, const SurfaceState& s);
  /// Solid particles: a fluid node next to an enclosed node whose link the cast missed.
  void add_unmatched_links(std::size_t p, const SurfaceState& s, const std::vector<LinkCut>& found);
  /// Pairs of particles whose bounding boxes, grown by a link length, touch (periodic images too).
  std::vector<std::pair<std::size_t, std::size_t>> close_pairs(
      const std::vector<SurfaceState>& surfaces) const;
  /// NumericalInstability "particle overlap" when p's and q's enclosed nodes intersect.
  void refuse_shared_nodes(std::size_t p, std::size_t q, const std::vector<std::int64_t>& a,
                           const std::vector<std::int64_t>& b, long step) const;
  /// Links of different particles that meet at one node: a (node, direction) two surfaces cut goes
  /// to the crossing nearer the node with close surfaces allowed, and stops the run otherwise
  /// ("particles too close", as do opposite links of one fluid node whose link-wise gap
  /// (q_p + q_q) |c_i| of paper 2.5 is below a lattice spacing). Returns the links dropped.
  std::int64_t settle_close_links(const std::vector<std::pair<std::size_t, std::size_t>>& close,
                                  long step);
  [[noreturn]] void stop_too_close(std::size_t p, std::size_t q, std::int64_t node, int dir,
                                   long step, const std::string& what) const;
  void update_interior_tau(FluidSolver& solver, std::size_t p, bool first);
  void refill(FluidSolver& solver, std::size_t p, const SurfaceState& s, BoundaryUpdate& u);
  /// Appends a link with u_b interpolated at its crossing, flagged where another particle's list
  /// may hold it.
  void add_link(State& st, const SurfaceState& s, const LinkCut& cut) const;
  /// The link leaves the box through a Lees-Edwards face (from the top layer up, the bottom down).
  bool through_shear_face(const MovingLink& l) const;
  /// Where a link crosses the surface it was found on (solver frame, unwrapped).
  static std::array<double, 3> crossing_point(const State& st, const LinkCut& cut);
  static void sort_links(State& st);

  FluidParams fluid_;
  LatticeExtent lattice_;
  std::vector<ParticleSpec> specs_;
  std::vector<State> state_;
  std::vector<std::uint8_t> mask_, scratch_;
  /// Between Lees-Edwards faces with membranes: the nodes inside one (for the faces'
  /// interpolation next to a surface, FluidSolver::set_membrane_inside); else empty.
  std::vector<std::uint8_t> inside_;
  /// Per lattice link (node * 19 + direction): how many particles' link lists hold it
  /// (list_candidates; 19 bytes a node, touched only where a list is rebuilt); empty with fewer
  /// than two particles.
  std::vector<std::uint8_t> listed_;
  /// Per node, bit d: lattice link (node, d) is held by two lists or more (twice_), by one or more
  /// (once_, only without the near-contact model): what shared_candidate reads, 4 bytes a node.
  std::vector<std::uint32_t> twice_, once_;
  bool initialised_ = false;
  bool any_solid_ = false;
  bool allow_close_ = false;
  double mass_added_ = 0.0, mass_removed_ = 0.0;
  UpdateSeconds seconds_;
  double link_mass_rate_ = 0.0, mass_links_ = 0.0;
  bool crossed_face_ =
      false;  ///< a link went through a Lees-Edwards face since the last correction
  double mass_corrected_ = 0.0;
};

}  // namespace lbfea::fluid
