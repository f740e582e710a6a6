// Lees-Edwards shear-periodic faces (paper section 2.6; Lees & Edwards 1972, in lattice Boltzmann
// form Wagner & Pagonabarraga, J. Stat. Phys. 107, 521, 2002).
//
// Geometry (the paper's axes: flow e1 = x, shear e2 = y, vorticity e3 = z). The box is periodic in
// x and z. Its image above (across y_high) is displaced by +Delta(t) along x and moves at +U; the
// image below by -Delta and at -U, with
//   U = gammadot L2  (the velocity jump across the box, L2 = ny),   Delta(t) = U t (mod nx).
// The paper writes the transform with U = +-gammadot L2 / 2: that is each face's velocity relative
// to the box centre, not the jump a population sees when it crosses. The jump is U: a uniform shear
// u_x = gammadot (y - L2/2) then continues exactly into both images, which
// `LeesEdwards.UniformShearStaysExact` checks to round-off (with U/2 it drifts at once).
//
// A population leaving through y_high at time t re-enters at y = 0 from the image below:
//   arriving at node (x, 0, z) along c_i (c_iy = +1), it left the top layer of the original box at
//   x_s = x - c_ix + Delta(t), z_s = z - c_iz (both wrapped), and it is Galilean-transformed to the
//   frame of the box by the velocity of the image it came from, -U e_x:
//     f_i' = f*_i + f_eq_i(rho, u - U e_x) - f_eq_i(rho, u)
//   (rho, u the moments of the source node; u as the collision sees it, force included). Through
//   y_low the signs flip (x_s = x - c_ix - Delta, +U). Delta(t) is taken at the time of the
//   collision that produced f*: the population left the image where the image was at t.
// x_s is not a node when Delta is not an integer: the transformed values along the source row are
// interpolated at m = floor(x_s), s = x_s - m, either
//   cubic (default): Lagrange through m - 1 .. m + 2, local error O(h^4 g'''');
//   linear: (1 - s) g(m) + s g(m + 1), local error O(h^2 g''), never overshoots.
// Which one matters: the interpolation acts on one layer of nodes every step, so its local error
// is made on a fraction 1/N of the box every step. Linear interpolation is a numerical diffusion
// of O(1) lattice units on that layer, and the sheared wave converges at first order only (measured
// 1.2 over N = 24..96); cubic keeps the method's second order (`LeesEdwards.ShearedWave*`).
//
// Mass: both steps conserve it exactly. The interpolation moves each source value with weights
// summing to one along a periodic row; the Galilean terms of the five directions that cross a face
// sum to zero at every node (for D3Q19 with the second-order equilibrium: sum w_i c_ix over them is
// 0 and the quadratic terms cancel, 4.5 sum w c_x^2 = 1.5 sum w = 1/4). `LeesEdwards.MassIsKept`
// measures the drift over 10^4 steps (round-off).
//
// AA pattern: after the even half-step the post-collision f*_i of a node sits in its own slot
// opposite(i) and the odd half gathers direction i at d from slot opposite(i) of d - c_i (a ghost
// here); after the odd half f*_i sits in slot i of s + c_i and the next even half reads slot i of
// d. All sources are read into a buffer before any destination is written (two OpenMP loops with a
// barrier between), each destination is written by one thread, and no result depends on the
// thread count. A box with no Lees-Edwards faces builds nothing and calls nothing.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "fluid_lbm/boundary/faces.hpp"
#include "fluid_lbm/collision/collision.hpp"
#include "fluid_lbm/lattice/grid.hpp"

namespace lbfea::fluid {

/// The x offset of the image above at time t: U t reduced to [0, nx).
double lees_edwards_offset(double velocity, long t, int nx);
/// Weights of the stencil nodes m - 1 .. m + 2 at fraction s in [0, 1) (linear: the middle two).
std::array<double, 4> interpolation_weights(double s, bool cubic);

template <class T>
class LeesEdwardsFaces {
 public:
  LeesEdwardsFaces() = default;  ///< none
  /// velocity: U, the x-velocity of the image above relative to the box (lattice units);
  /// offset_velocity: the rate of the offset Delta (U, or 0 for a held offset, faces.hpp).
  LeesEdwardsFaces(const Grid& g, std::int64_t stride, double velocity, double offset_velocity,
                   LeesEdwardsInterpolation interpolation);
  bool active() const { return active_; }
  double velocity() const { return velocity_; }

  /// Reads and transforms the populations leaving through a y face from row r (y = r % ny,
  /// z = r / ny) if it is a source layer; called by the half-step's sweep right after row r.
  template <bool Odd, bool Force>
  void source_row(const T* f, const BodyForce<T>& F, int r) {
    const int y = r % g_.ny, z = r / g_.ny;
    if (y == side_[0].source_y) transform_sources<Odd, Force>(f, F, 0, z);
    if (y == side_[1].source_y) transform_sources<Odd, Force>(f, F, 1, z);
  }
  /// Fills the slots the next half-step reads for every population that crossed a y face during
  /// the half-step of time t just taken (its sources read by source_row during the sweep). Call
  /// inside the parallel region after the sweep's barrier; collective.
  template <bool Odd>
  void apply(T* f, long t);
  /// Nodes that are not fluid (inside a solid particle; FluidSolver::set_node_mask), or nullptr.
  /// Their values in a source layer are not sent across: each is replaced by the linear
  /// interpolation along the row between the nearest fluid nodes on either side, so that a fluid
  /// node next to a solid through the face receives fluid populations (measured on a rigid sphere
  /// centred on the face: docs/formulas.md, "Particle images"). Not owned.
  void set_mask(const std::vector<std::uint8_t>* mask) { mask_ = mask; }
  /// Surfaces across a face: the moving links along +-x in the two face layers, as (x, y, z, dir)
  /// (FluidSolver::set_moving_link_parts, every time they are installed). Such a link says a
  /// surface passes between two neighbours of a source row; the stencil of a destination does not
  /// reach across it: it falls back to linear interpolation between the two nodes around the
  /// source point, or to the nearer of them when the surface passes between those two (first
  /// order there, the interpolation's mass kept by the coupled fluid's correction). Rows without
  /// such a link are interpolated as before. Replaces the last set.
  void set_barriers(std::span<const std::array<int, 4>> links);
  /// Nodes inside a membrane (one byte per node, non-zero inside), or nullptr: where the surface
  /// passes between the two nodes around a source point, the one on the destination's side is
  /// taken (rather than the nearer). Not owned.
  void set_inside(const std::vector<std::uint8_t>* inside) { inside_ = inside; }

 private:
  static constexpr int kCrossing = 5;  ///< D3Q19 directions with c_y = +1 (or -1)
  struct Side {
    int source_y = 0, dest_y = 0;  ///< the layer the populations leave, and the one they enter
    double shift_sign = 0.0;       ///< x_s = x - c_x + shift_sign Delta
    double velocity = 0.0;         ///< the Galilean shift of the transform
    std::array<int, kCrossing> dir{};
  };

  template <bool Odd, bool Force>
  void transform_sources(const T* f, const BodyForce<T>& F, int side, int z);
  template <bool Odd>
  void write_destinations(T* f, int side, int z, double delta);
  /// Replaces the masked nodes' values in side's source row z (set_mask).
  void fill_solid_sources(int side, int z);
  /// A surface passes between source nodes n1 and n2 around destination x's source point: take
  /// n1 (true) or n2 (set_inside).
  bool nearer_on_my_side(int side, int x, int z, int zs, int n1, int n2, double frac) const;

  Grid g_;
  std::int64_t st_ = 0;
  double velocity_ = 0.0, offset_velocity_ = 0.0;
  bool active_ = false, cubic_ = true;
  std::array<Side, 2> side_{};
  /// The transformed post-collision values of each side's source layer, [side][k][z][j], each row
  /// unrolled twice with a wrap on both ends: row[j] holds x = (j - 1) mod nx for j in 0..2 nx + 3,
  /// so a stencil never needs a modulo.
  std::vector<double> buffer_;
  const std::vector<std::uint8_t>* mask_ = nullptr;
  const std::vector<std::uint8_t>* inside_ = nullptr;
  /// Per side's source layer, row z, node x: a surface between x and x + 1 (set_barriers); per
  /// row, how many; the entries set, to clear them next time.
  std::vector<std::uint8_t> barrier_;
  std::vector<int> row_barriers_;
  std::vector<std::size_t> barriers_set_;
  std::size_t barrier_at(int side, int z, int x) const {
    return (std::size_t(side) * std::size_t(g_.nz) + std::size_t(z)) * std::size_t(g_.nx) +
           std::size_t(x);
  }
  std::size_t row_length() const { return 2 * std::size_t(g_.nx) + 4; }
  std::size_t plane(int side, int k, int z) const {
    return ((std::size_t(side) * kCrossing + std::size_t(k)) * std::size_t(g_.nz) +
            std::size_t(z)) *
           row_length();
  }
};

}  // namespace lbfea::fluid
