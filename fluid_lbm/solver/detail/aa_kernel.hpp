// The two half-steps of the AA pattern over the interior of the box (private to the solver).
// Rows along x are the vectorised inner loop; rows are shared between threads by a static schedule.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "fluid_lbm/collision/collision.hpp"
#include "fluid_lbm/lattice/grid.hpp"

namespace lbfea::fluid::detail {

/// The relaxation operator at a node: uniform, or built from a per-node tau.
template <class Op, bool NodeTau, class T>
LBFEA_FLUID_INLINE Op op_at(const Op& uniform, const T* tau, std::int64_t node, T lambda) {
  if constexpr (NodeTau)
    return Op::at(tau[node], lambda);
  else
    return uniform;
}

/// Where direction I of node `node` is read from and written to in each half-step. Addresses are
/// computed from scalars (no arrays of pointers), so the compiler sees 38 unit-stride streams.
struct Streams {
  std::int64_t st, sx, sxy;
  template <int I>
  LBFEA_FLUID_INLINE std::int64_t offset() const {
    return d3q19::c[I][0] + sx * d3q19::c[I][1] + sxy * d3q19::c[I][2];
  }
  template <int I>
  LBFEA_FLUID_INLINE std::int64_t even_read(std::int64_t node) const {
    return I * st + node;
  }
  template <int I>
  LBFEA_FLUID_INLINE std::int64_t even_write(std::int64_t node) const {
    return d3q19::opposite(I) * st + node;
  }
  template <int I>
  LBFEA_FLUID_INLINE std::int64_t odd_read(std::int64_t node) const {
    return d3q19::opposite(I) * st + node - offset<I>();
  }
  template <int I>
  LBFEA_FLUID_INLINE std::int64_t odd_write(std::int64_t node) const {
    return I * st + node + offset<I>();
  }
};

/// The 19 loads and stores of one node, unrolled at compile time so that the loop over x (not
/// over directions) is the one the compiler vectorises.
template <bool Odd, class T, std::size_t... I>
LBFEA_FLUID_INLINE void load_all(T (&v)[d3q19::Q], const T* __restrict f, const Streams& s,
                                 std::int64_t node, std::index_sequence<I...>) {
  if constexpr (Odd)
    ((v[I] = f[s.odd_read<int(I)>(node)]), ...);
  else
    ((v[I] = f[s.even_read<int(I)>(node)]), ...);
}
template <bool Odd, class T, std::size_t... I>
LBFEA_FLUID_INLINE void store_all(const T (&v)[d3q19::Q], T* __restrict f, const Streams& s,
                                  std::int64_t node, std::index_sequence<I...>) {
  if constexpr (Odd)
    ((f[s.odd_write<int(I)>(node)] = v[I]), ...);
  else
    ((f[s.even_write<int(I)>(node)] = v[I]), ...);
}

/// Nothing to do after a row (the default of half_step).
struct NoRowHook {
  template <class T>
  void operator()(int, const T*) const {}
};

/// One half-step over all interior rows; call inside a parallel region.
///   even (Odd = false): each node reads its own slots, collides, writes the opposite slots;
///   odd  (Odd = true):  each node gathers from its neighbours' opposite slots, collides, and
///                       scatters into its neighbours' slots.
/// `row_done(r, f)` runs on the thread that swept row r (y = r % ny, z = r / ny) right after it,
/// while the row's populations are still in cache (the Lees-Edwards faces read their source layers
/// there); a row's post-collision populations are final once its own sweep is done. It gets f
/// (the restrict pointer) so that its reads are based on it.
template <bool Odd, class T, bool Force, bool NodeTau, class Op, class RowHook = NoRowHook>
void half_step(T* __restrict f, std::int64_t st, const Grid g, const Op op, const BodyForce<T> F,
               const T* tau, T lambda, const RowHook row_done = {}) {
  // Everything is taken by value: a parameter read through a reference could alias the stores
  // into f and would block vectorisation.
  using namespace d3q19;
  const Streams s{st, g.sx(), g.sxy()};
  const int rows = g.ny * g.nz;
  const std::int64_t nx = g.nx;
#pragma omp for schedule(static)
  for (int r = 0; r < rows; ++r) {
    const std::int64_t row = g.index(0, r % g.ny, r / g.ny);
#pragma GCC ivdep
    for (std::int64_t x = 0; x < nx; ++x) {
      T v[Q];
      load_all<Odd>(v, f, s, row + x, std::make_index_sequence<Q>{});
      collide<T, Force>(v, op_at<Op, NodeTau>(op, tau, row + x, lambda), F);
      store_all<Odd>(v, f, s, row + x, std::make_index_sequence<Q>{});
    }
    if constexpr (!std::is_same_v<RowHook, NoRowHook>) row_done(r, static_cast<const T*>(f));
  }
}

/// A boundary link list; destinations are distinct and never a source of the same list.
/// Wait = false leaves out the closing barrier, for a caller whose next loop writes other slots
/// and ends in a barrier itself (the Lees-Edwards faces).
template <bool Wait = true, class T, class Link>
void apply_links(T* __restrict f, const Link* links, std::int64_t n) {
  if constexpr (Wait) {
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < n; ++k) f[links[k].dst] = f[links[k].src] + links[k].add;
  } else {
#pragma omp for schedule(static) nowait
    for (std::int64_t k = 0; k < n; ++k) f[links[k].dst] = f[links[k].src] + links[k].add;
  }
}

/// One moving-boundary link's storage slots for one parity: where the post-collision population
/// leaving the fluid node towards the boundary sits (src) and where its bounce-back arrives (dst).
/// 32-bit offsets into the population array (FluidSolver refuses lattices too large for them):
/// the bounce-back sweep streams these lists once per step, so their size is its cost.
struct MovingPair {
  std::uint32_t src, dst;
};

/// Applies moving-boundary links in two phases (read all sources, then write all destinations), so
/// a destination may be another link's source (a membrane: fluid on both sides). `add` is
/// -6 w_i (c_i . u_b) per link, eq. (2.14). Records the momentum bracket of each link relative to
/// the rest state, m = (f* - w_i) + (f_i' - w_i). Call inside a parallel region.
template <class T>
void apply_moving_links(T* __restrict f, const MovingPair* pairs, const T* add, std::int64_t n,
                        T* value, double* momentum) {
#pragma omp for schedule(static)
  for (std::int64_t k = 0; k < n; ++k) {
    const T out = f[pairs[k].src];
    const T back = out + add[k];
    value[k] = back;
    momentum[k] = double(out) + double(back);
  }
#pragma omp for schedule(static)
  for (std::int64_t k = 0; k < n; ++k) f[pairs[k].dst] = value[k];
}

}  // namespace lbfea::fluid::detail
