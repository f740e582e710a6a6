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
//   Surfaces across a face (particle/shear_images.hpp) break this: a moving link from a source
// node through the face bounces f*_i back to its node (a cut source: it does not cross, yet the
// interpolation still carries it), and one from a destination node overwrites what the faces
// delivered there (a cut destination). `set_cut_links` takes those links each time they are
// installed, and each row (side, direction, z) with a cut is balanced after it is written: its
// uncut destinations get, in equal shares, the difference between what its uncut sources export
// and what they receive, in full populations (stored values are f - w_i, so a row with n_s cut
// sources and n_d cut destinations also owes (n_d - n_s) w_i). Nodes inside a solid (the node
// mask) are neither: their populations are not fluid, so in a cut row they are left out of both
// the export and the receivers. A cut source's Galilean term stays
// in the export (only its raw f*_i - w_i is taken out): the bounce-back keeps f* untransformed,
// and the five terms of a node sum to zero only together; taking the whole transformed value out
// leaves the other four's sum, about 3 w_i c_x U per cut link and step, in the fluid (measured:
// about 40 times the defect it was meant to remove). Rows without cuts are not touched, and a box
// without links through the faces pays a few empty-list checks per row. The balance spreads the
// defect over the whole row, not near the surface: it keeps the mass, it does not make the
// interpolation next to the surface any more accurate.
// `ShearImages.MassWithAMembraneAcrossTheFace` measures it (a membrane at rest and moving across
// the face: round-off, from 2.1e-5 of the mass lost in 2000 steps without the balance). Not
// solved: a solid across the face, whose nodes in a face layer exchange populations with the
// fluid also in rows without a cut (docs/formulas.md, "Lees-Edwards").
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

/// A moving-boundary link through a Lees-Edwards face: from node (x, y, z) of the top layer
/// (y = ny - 1) along a direction with c_y = +1, or of the bottom layer (y = 0) with c_y = -1.
struct ShearedLink {
  int x = 0, y = 0, z = 0, dir = 0;
};

/// The x positions of one kind of cut (sources or destinations) per row (side, k, z) of the
/// faces, sorted; rebuilt in time proportional to the number of cuts (the rows used last time are
/// cleared, not all of them).
class ShearedCuts {
 public:
  void resize(std::size_t rows) { span_.assign(rows, {0, 0}); }
  /// keys: row * nx + x, any order, distinct; sorted in place.
  void rebuild(std::vector<std::uint64_t>& keys, int nx);
  std::span<const int> at(std::size_t row) const {
    return {x_.data() + span_[row][0], x_.data() + span_[row][1]};
  }
  /// Index of row's first cut in the whole list (cuts are numbered row after row).
  std::size_t first(std::size_t row) const { return span_[row][0]; }
  std::size_t size() const { return x_.size(); }

 private:
  std::vector<int> x_;
  std::vector<std::array<std::uint32_t, 2>> span_;  ///< per row: [begin, end) into x_
  std::vector<std::uint32_t> used_;                 ///< rows with cuts
};

template <class T>
class LeesEdwardsFaces {
 public:
  LeesEdwardsFaces() = default;  ///< none
  /// velocity: U, the x-velocity of the image above relative to the box (lattice units).
  LeesEdwardsFaces(const Grid& g, std::int64_t stride, double velocity,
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
  /// The moving links that cross the faces (FluidSolver::set_moving_link_parts, every time they
  /// are installed): the rows they cut are balanced (see "Mass" above). Replaces the last set.
  void set_cut_links(std::span<const ShearedLink> links);
  /// Nodes that are not fluid (FluidSolver::set_node_mask: inside a solid), or nullptr: a cut
  /// row's balance leaves them out on both ends. Not owned.
  void set_mask(const std::vector<std::uint8_t>* mask) { mask_ = mask; }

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
  /// The raw f*_i of the cut sources of rows (side, k, z), kept for balance_row.
  template <bool Odd>
  void keep_cut_sources(const T* f, int side, int z);
  /// Spreads over the uncut destinations of row (side, k, z) what it delivers too much or too
  /// little; rows without cuts return at once.
  template <bool Odd>
  void balance_row(T* f, int side, int k, int z, int zs);
  /// Node (x, y, z) is fluid (no mask, or its mask entry zero).
  bool fluid(int x, int y, int z) const {
    return mask_ == nullptr ||
           (*mask_)[std::size_t(x) +
                    std::size_t(g_.nx) * (std::size_t(y) + std::size_t(g_.ny) * z)] == 0;
  }
  /// Where destination x of row (side, z) along direction i is written (see write_destinations).
  template <bool Odd>
  std::int64_t dest_slot(int side, int i, int x, int z) const {
    const std::int64_t d = g_.index(x, side_[std::size_t(side)].dest_y, z);
    return Odd ? std::int64_t(i) * st_ + d
               : std::int64_t(d3q19::opposite(i)) * st_ + d - g_.offset(i);
  }

  Grid g_;
  std::int64_t st_ = 0;
  double velocity_ = 0.0;
  bool active_ = false, cubic_ = true;
  std::array<Side, 2> side_{};
  /// The transformed post-collision values of each side's source layer, [side][k][z][j], each row
  /// unrolled twice with a wrap on both ends: row[j] holds x = (j - 1) mod nx for j in 0..2 nx + 3,
  /// so a stencil never needs a modulo.
  std::vector<double> buffer_;
  std::size_t row_length() const { return 2 * std::size_t(g_.nx) + 4; }
  std::size_t row_id(int side, int k, int z) const {
    return (std::size_t(side) * kCrossing + std::size_t(k)) * std::size_t(g_.nz) + std::size_t(z);
  }
  /// Rows cut by moving links (set_cut_links): sources whose population the link bounces back,
  /// and destinations whose delivered value the link overwrites.
  ShearedCuts cut_source_, cut_dest_;
  std::vector<double> cut_raw_;       ///< per cut source: its f*_i - w_i this half-step
  std::array<int, d3q19::Q> k_of_{};  ///< direction -> its index k on its side
  std::vector<std::uint64_t> keys_;   ///< set_cut_links' scratch
  const std::vector<std::uint8_t>* mask_ = nullptr;
  std::size_t plane(int side, int k, int z) const {
    return ((std::size_t(side) * kCrossing + std::size_t(k)) * std::size_t(g_.nz) +
            std::size_t(z)) *
           row_length();
  }
};

}  // namespace lbfea::fluid
