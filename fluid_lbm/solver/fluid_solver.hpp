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
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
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
  double tau = 0.8;          ///< > 1/2; nu = (tau - 1/2)/3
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

/// Sums and extremes over the box, found in one pass (periodic checks).
struct Diagnostics {
  double mass = 0.0;                              ///< sum of rho
  std::array<double, 3> momentum{0.0, 0.0, 0.0};  ///< sum of rho u (force-corrected)
  double max_mach = 0.0;                          ///< max |u| / c_s
  std::array<int, 3> max_mach_node{0, 0, 0};
  bool finite = true;                             ///< no NaN/Inf in any population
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
  virtual Diagnostics diagnose() const = 0;
  virtual const FluidParams& params() const = 0;
  virtual Precision precision() const = 0;
  virtual std::size_t bytes() const = 0;  ///< population storage
};

}  // namespace lbfea::fluid
