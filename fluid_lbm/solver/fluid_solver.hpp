// The D3Q19 lattice-Boltzmann fluid of paper section 2.1 in a box: one time step of (2.1) (BGK or
// TRT collision, Guo body force) followed by streaming, with periodic, bounce-back or moving-wall
// faces (2.14). Lattice units throughout (dx = dt = 1, rho0 = 1).
//
// Time stepping uses the AA pattern (Bailey et al. 2009) on a single population array:
//   even step: each node reads its own 19 slots, collides, and writes the results back into the
//              opposite slots (no neighbour access);
//   odd step:  each node gathers its incoming populations from its neighbours' opposite slots,
//              collides, and scatters the results into the neighbours' slots.
// Both read and write exactly the slots they touch, so one pass over memory per step and no second
// array. Box faces are sparse link lists (boundary/faces.hpp) applied after each half.
//
// Precision: double, or float holding deviations f_i - w_i. Collision, precision and the optional
// per-node relaxation time are compile-time choices inside; FluidSolver is the run-time seam.
// All loops use OpenMP static schedules and every reduction sums per z-plane in a fixed order, so
// results are bit-identical for any thread count.
//
// Moving boundaries (particle surfaces, paper section 2.3): `set_moving_links` installs a sparse
// list of cut links, applied after the box faces at the end of every half-step (so they take
// precedence over a periodic copy across a face). For a link from fluid node r along c_i, crossing
// the boundary that moves at u_b there, (2.14) with beta = 3 w_i and the reference density rho0 =
// 1:
//   f_i'(r, t+1) = f*_i(r, t) - 6 w_i (c_i . u_b)        (i' = opposite(i), back into the fluid)
// and the momentum exchange (2.13) of that link during the step, the force BY the fluid ON the
// boundary (positive along c_i when the fluid pushes the boundary along c_i), taken relative to
// the rest state f = w_i:
//   F = c_i [(f*_i - w_i) + (f_i' - w_i)] = 2 c_i [f*_i - w_i - 3 w_i (c_i . u_b)].
// The rest part 2 w_i c_i left out is the reference pressure rho0 c_s^2 = 1/3: it sums to zero
// over any closed surface (links pair up along every lattice line, so totals, torques and the
// momentum balance are unchanged), but spread to the nodes it would squeeze a deformable particle
// with an isotropic pressure its stress-free state already carries, and on a membrane the few
// unpaired links that graze it (crossing twice) would turn it into a spurious normal load.
// `link_momentum()` holds the bracket m per link (F = c_i m) of the last step taken.
// Links are applied in two phases (read all, then write all), so the two links of one lattice link
// cut by a membrane (fluid on both sides) swap correctly. With no links, nothing is done.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fluid_lbm/boundary/faces.hpp"
#include "fluid_lbm/lattice/grid.hpp"

namespace lbfea::fluid {

enum class CollisionKind { Bgk, Trt };
enum class Precision { Double, Float };

/// What a box of fluid is: size, operator, viscosity, force, faces.
struct FluidParams {
  Grid grid{8, 8, 8};
  CollisionKind collision = CollisionKind::Bgk;
  double tau = 0.8;  ///< > 1/2; nu = (tau - 1/2)/3
  double trt_lambda = 3.0 / 16.0;
  std::array<double, 3> body_force{0.0, 0.0, 0.0};  ///< per unit volume, lattice units
  BoxFaces faces{};
};

/// Density and velocity at one node (initial conditions).
struct NodeState {
  double rho = 1.0;
  std::array<double, 3> u{0.0, 0.0, 0.0};
};
using InitialField = std::function<NodeState(int x, int y, int z)>;

/// One lattice link cut by a moving boundary: from fluid node `node` (interior index, x fastest:
/// x + nx (y + ny z)) along D3Q19 direction `dir` (1..18), the boundary moving at `ub` (lattice
/// units) where the link crosses it.
struct MovingLink {
  std::int64_t node = 0;
  int dir = 0;
  std::array<double, 3> ub{0.0, 0.0, 0.0};
};

/// Sums and extremes over the box, found in one pass (periodic checks).
struct Diagnostics {
  double mass = 0.0;                              ///< sum of rho
  std::array<double, 3> momentum{0.0, 0.0, 0.0};  ///< sum of rho u (force-corrected)
  double max_mach = 0.0;                          ///< max |u| / c_s
  std::array<int, 3> max_mach_node{0, 0, 0};
  bool finite = true;  ///< no NaN/Inf in any population
  std::array<int, 3> first_nonfinite_node{0, 0, 0};
};

class FluidSolver {
 public:
  virtual ~FluidSolver() = default;
  static std::unique_ptr<FluidSolver> create(const FluidParams& p, Precision precision);

  /// Sets every node to the equilibrium of fn(x, y, z) (velocity as seen with the force, i.e. the
  /// macroscopic velocity that macroscopic() will return), and the time to 0.
  virtual void initialize(const InitialField& fn) = 0;
  /// A relaxation time per node (x fastest, then y, then z), replacing the uniform tau; e.g. the
  /// inner fluid of a capsule. Each value must be > 1/2.
  virtual void set_relaxation_field(const std::vector<double>& tau) = 0;
  /// Advances n time steps.
  virtual void advance(long n) = 0;
  virtual long time() const = 0;
  /// rho (n nodes) and u (3 n, interleaved), x fastest, at the current time.
  virtual void macroscopic(std::vector<double>& rho, std::vector<double>& u) const = 0;
  /// Sums over the nodes that are fluid: a node whose mask entry is non-zero (see set_node_mask) is
  /// skipped (the inside of a solid particle).
  virtual Diagnostics diagnose() const = 0;

  /// Replaces the moving-boundary links (see the header comment); an empty list removes them.
  void set_moving_links(const std::vector<MovingLink>& links) {
    const std::span<const MovingLink> all(links);
    set_moving_link_parts(std::span(&all, 1));
  }
  /// The same for a list given in consecutive parts (one per particle; link k of the whole list,
  /// as link_momentum() numbers them, is part 0's links, then part 1's, ...), installed in
  /// parallel.
  virtual void set_moving_link_parts(std::span<const std::span<const MovingLink>> parts) = 0;
  /// Per link of the last step taken: m = f*_i + f_i' (force on the boundary F = c_i m).
  virtual const std::vector<double>& link_momentum() const = 0;
  /// Nodes excluded from diagnose() (one byte per interior node, x fastest; non-zero = excluded),
  /// or nullptr for none. Not owned: the caller keeps it alive and current.
  virtual void set_node_mask(const std::vector<std::uint8_t>* mask) = 0;
  /// Nodes inside a membrane (one byte per interior node, non-zero inside), or nullptr: the
  /// Lees-Edwards faces' interpolation next to a surface through a face keeps to the destination's
  /// side (boundary/lees_edwards.hpp); ignored without those faces. Not owned.
  virtual void set_membrane_inside(const std::vector<std::uint8_t>* inside) = 0;
  /// Sets the populations arriving at node (x, y, z) at the current time to the equilibrium of s
  /// (the refill of a node a particle uncovers); s.u is the macroscopic (force-corrected) velocity.
  virtual void set_node_state(int x, int y, int z, const NodeState& s) = 0;
  /// Density and force-corrected velocity at one node at the current time.
  virtual NodeState node_state(int x, int y, int z) const = 0;
  /// Adds `delta` to the density of every node not masked (set_node_mask): w_i delta to each of
  /// its arriving populations, which leaves its momentum as it is. A mass correction (see
  /// ParticleBoundary::correct_shear_face_mass); one pass over the populations.
  virtual void add_density(double delta) = 0;
  /// The x-momentum that crossed the plane between node layers y and y + 1 (0 <= y < ny - 1) in
  /// the +y direction during the last streaming, per unit area (mean over the plane): the
  /// populations now arriving at layer y + 1 from below minus those arriving at layer y from
  /// above, sum c_ix f_i. Exact in the lattice (no viscosity model); minus it is the shear stress
  /// sigma_xy carried through the plane.
  virtual double x_momentum_flux(int y) const = 0;
  /// Changes the relaxation time at the given nodes (interior index, x fastest). Needs a
  /// relaxation field (set_relaxation_field) already in place.
  virtual void set_node_relaxation(const std::vector<std::int64_t>& nodes, double tau) = 0;
  virtual const FluidParams& params() const = 0;
  virtual Precision precision() const = 0;
  virtual std::size_t bytes() const = 0;  ///< population storage
  /// Threads a step runs on: OpenMP's, or 1 for boxes too small to share (results are the same).
  virtual int threads() const = 0;
  /// The evolving state (populations, time, per-node relaxation times) into `out`, and back: an
  /// iterated coupling step rolls the fluid back to the start of the step between iterations. The
  /// moving links and the node mask are not part of it (the caller installs them every step).
  virtual void save(std::vector<std::byte>& out) const = 0;
  virtual void restore(const std::vector<std::byte>& in) = 0;
};

}  // namespace lbfea::fluid
