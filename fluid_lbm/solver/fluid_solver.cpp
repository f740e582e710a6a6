#include "fluid_lbm/solver/fluid_solver.hpp"

#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <omp.h>

#include "fluid_lbm/boundary/lees_edwards.hpp"
#include "fluid_lbm/collision/collision.hpp"
#include "fluid_lbm/solver/detail/aa_kernel.hpp"

namespace lbfea::fluid {
namespace {

using namespace d3q19;

/// Below this many nodes a step is too short to share: thread barriers would cost more than the
/// work (results do not depend on the thread count either way).
constexpr std::int64_t kParallelNodes = 16384;

template <class T>
class LatticeSolver final : public FluidSolver {
 public:
  explicit LatticeSolver(const FluidParams& p)
      : p_(p),
        pop_(p.grid),
        links_(build_face_links<T>(p.grid, p.faces, pop_.stride())),
        force_(BodyForce<T>::make(p.body_force)) {
    if (p.faces.lees_edwards())
      shear_ = LeesEdwardsFaces<T>(p.grid, pop_.stride(), p.faces.lees_edwards_velocity,
                                   p.faces.lees_edwards_offset_velocity(),
                                   p.faces.lees_edwards_interpolation);
    T* f = pop_.data();
    const std::int64_t n = std::int64_t(pop_.stride()) * Q;
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < n; ++k) f[k] = T(0);  // first touch by the thread that works there
  }

  void initialize(const InitialField& fn) override {
    const Grid& g = p_.grid;
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          const NodeState s = fn(x, y, z);
          T v[Q];
          // The stored velocity is the one before half the force is added (see collision.hpp).
          equilibrium(v, s.rho, s.u[0] - 0.5 * p_.body_force[0] / s.rho,
                      s.u[1] - 0.5 * p_.body_force[1] / s.rho,
                      s.u[2] - 0.5 * p_.body_force[2] / s.rho);
          const std::int64_t node = g.index(x, y, z);
          for (int i = 0; i < Q; ++i) pop_[i][node] = v[i];
        }
    t_ = 0;
  }

  void set_relaxation_field(const std::vector<double>& tau) override {
    const Grid& g = p_.grid;
    if (std::int64_t(tau.size()) != g.interior_nodes())
      throw std::invalid_argument("relaxation field: one tau per node expected");
    tau_.assign(std::size_t(g.storage_nodes()), T(p_.tau));
    std::size_t k = 0;
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x, ++k) {
          if (!(tau[k] > 0.5)) throw std::invalid_argument("relaxation field: tau must be > 1/2");
          tau_[std::size_t(g.index(x, y, z))] = T(tau[k]);
        }
  }

  void advance(long n) override {
    const bool force = p_.body_force != std::array<double, 3>{0.0, 0.0, 0.0};
    const bool node_tau = !tau_.empty();
    if (p_.collision == CollisionKind::Bgk)
      dispatch<Bgk<T>>(n, force, node_tau);
    else
      dispatch<Trt<T>>(n, force, node_tau);
  }

  long time() const override {
    return t_;
  }

  void macroscopic(std::vector<double>& rho, std::vector<double>& u) const override {
    const Grid& g = p_.grid;
    rho.resize(std::size_t(g.interior_nodes()));
    u.resize(3 * rho.size());
#pragma omp parallel for schedule(static) if (g.interior_nodes() >= kParallelNodes)
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          double v[Q];
          gather(v, g.index(x, y, z));
          const std::size_t k = std::size_t(x) + std::size_t(g.nx) * (y + std::size_t(g.ny) * z);
          if (mask_ != nullptr && (*mask_)[k] != 0) {  // not fluid: reported at rest, rho0
            rho[k] = 1.0;
            for (int a = 0; a < 3; ++a) u[3 * k + a] = 0.0;
            continue;
          }
          double m[4];
          node_moments(v, m);
          rho[k] = m[0];
          for (int a = 0; a < 3; ++a) u[3 * k + a] = m[1 + a];
        }
  }

  Diagnostics diagnose() const override {
    const Grid& g = p_.grid;
    std::vector<Diagnostics> plane(std::size_t(g.nz));
    std::vector<double> dmass(std::size_t(g.nz), 0.0);
    std::vector<std::int64_t> count(std::size_t(g.nz), 0);
    const std::uint8_t* mask = mask_ == nullptr ? nullptr : mask_->data();
#pragma omp parallel for schedule(static) if (g.interior_nodes() >= kParallelNodes)
    for (int z = 0; z < g.nz; ++z) {
      Diagnostics& d = plane[std::size_t(z)];
      double dm = 0.0;
      std::int64_t nodes = 0;
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          if (mask != nullptr && mask[x + std::int64_t(g.nx) * (y + std::int64_t(g.ny) * z)] != 0)
            continue;
          ++nodes;
          double v[Q];
          gather(v, g.index(x, y, z));
          bool finite = true;
          for (int i = 0; i < Q; ++i) finite = finite && std::isfinite(v[i]);
          if (!finite) {
            if (d.finite) d.first_nonfinite_node = {x, y, z};
            d.finite = false;
            continue;
          }
          double m[4];
          node_moments(v, m);
          dm += m[0] - 1.0;
          for (int a = 0; a < 3; ++a) d.momentum[a] += m[0] * m[1 + a];
          const double mach = std::sqrt((m[1] * m[1] + m[2] * m[2] + m[3] * m[3]) / cs2);
          if (mach > d.max_mach) {
            d.max_mach = mach;
            d.max_mach_node = {x, y, z};
          }
        }
      dmass[std::size_t(z)] = dm;
      count[std::size_t(z)] = nodes;
    }
    Diagnostics all;
    double dm = 0.0;
    std::int64_t fluid_nodes = 0;
    for (int z = 0; z < g.nz; ++z) {
      const Diagnostics& d = plane[std::size_t(z)];
      dm += dmass[std::size_t(z)];
      fluid_nodes += count[std::size_t(z)];
      for (int a = 0; a < 3; ++a) all.momentum[a] += d.momentum[a];
      if (d.max_mach > all.max_mach) {
        all.max_mach = d.max_mach;
        all.max_mach_node = d.max_mach_node;
      }
      if (!d.finite && all.finite) {
        all.finite = false;
        all.first_nonfinite_node = d.first_nonfinite_node;
      }
    }
    all.mass = double(fluid_nodes) + dm;
    return all;
  }

  void set_moving_link_parts(std::span<const std::span<const MovingLink>> parts) override {
    const Grid& g = p_.grid;
    const std::int64_t st = pop_.stride();
    std::vector<std::size_t> first(parts.size() + 1, 0);
    for (std::size_t p = 0; p < parts.size(); ++p) first[p + 1] = first[p] + parts[p].size();
    if (std::uint64_t(Q) * std::uint64_t(st) > std::uint64_t(UINT32_MAX))
      throw std::length_error(
          "moving links: the lattice has more than 2^32 population slots (about 226 million "
          "nodes), beyond the 32-bit link slots");
    moving_even_.resize(first.back());
    moving_odd_.resize(first.back());
    moving_add_.resize(first.back());
    moving_value_.resize(first.back());
    moving_momentum_.assign(first.back(), 0.0);
    const auto install = [&](const MovingLink& l, std::size_t k, std::int64_t n) {
      const int i = l.dir, o = opposite(i);
      const std::int64_t far = n + g.offset(i);  // far may be a ghost
      const double cu = c[i][0] * l.ub[0] + c[i][1] * l.ub[1] + c[i][2] * l.ub[2];
      // Even: r's post-collision f*_i sits in its own slot o; r's odd half gathers direction o
      // from slot i of r + c_i. Odd: r scattered f*_i into slot i of r + c_i; r's next even half
      // reads direction o from its own slot o.
      moving_even_[k] = {std::uint32_t(std::int64_t(o) * st + n),
                         std::uint32_t(std::int64_t(i) * st + far)};
      moving_odd_[k] = {std::uint32_t(std::int64_t(i) * st + far),
                        std::uint32_t(std::int64_t(o) * st + n)};
      moving_add_[k] = T(-6.0 * weight(i) * cu);
    };
    const bool sheared = shear_.active();
    barrier_parts_.resize(parts.size());
#pragma omp parallel for schedule(dynamic) if (first.back() >= 4096)
    for (std::size_t p = 0; p < parts.size(); ++p) {
      // A particle's links come sorted by node: the storage index is found once per node.
      std::int64_t node = -1, n = 0;
      int x = 0, y = 0, z = 0;
      barrier_parts_[p].clear();
      for (std::size_t j = 0; j < parts[p].size(); ++j) {
        const MovingLink& l = parts[p][j];
        if (l.node != node) {
          node = l.node;
          x = int(node % g.nx);
          y = int((node / g.nx) % g.ny);
          z = int(node / (std::int64_t(g.nx) * g.ny));
          n = g.index(x, y, z);
        }
        install(l, first[p] + j, n);
        // Lees-Edwards faces: a link along +-x in a face layer is a surface across a source row.
        if (sheared && (y == 0 || y == g.ny - 1) && c[l.dir][1] == 0 && c[l.dir][2] == 0)
          barrier_parts_[p].push_back({x, y, z, l.dir});
      }
    }
    if (sheared) {
      barriers_.clear();
      for (const auto& part : barrier_parts_)
        barriers_.insert(barriers_.end(), part.begin(), part.end());
      shear_.set_barriers(barriers_);
    }
  }
  const std::vector<double>& link_momentum() const override {
    return moving_momentum_;
  }
  void set_node_mask(const std::vector<std::uint8_t>* mask) override {
    if (mask != nullptr && std::int64_t(mask->size()) != p_.grid.interior_nodes())
      throw std::invalid_argument("node mask: one entry per node expected");
    mask_ = mask;
    if (shear_.active()) shear_.set_mask(mask);
  }

  void set_node_state(int x, int y, int z, const NodeState& s) override {
    double v[Q];
    equilibrium(v, s.rho, s.u[0] - 0.5 * p_.body_force[0] / s.rho,
                s.u[1] - 0.5 * p_.body_force[1] / s.rho, s.u[2] - 0.5 * p_.body_force[2] / s.rho);
    const std::int64_t node = p_.grid.index(x, y, z);
    // The arriving populations: own slots before an even half-step, the neighbours' opposite
    // slots before an odd one (the inverse of gather()).
    if ((t_ & 1) == 0)
      for (int i = 0; i < Q; ++i) pop_[i][node] = T(v[i]);
    else
      for (int i = 0; i < Q; ++i) pop_[opposite(i)][node - p_.grid.offset(i)] = T(v[i]);
  }

  void set_membrane_inside(const std::vector<std::uint8_t>* inside) override {
    if (shear_.active()) shear_.set_inside(inside);
  }

  void add_density(double delta) override {
    const Grid& g = p_.grid;
    const std::uint8_t* mask = mask_ != nullptr ? mask_->data() : nullptr;
    const bool even = (t_ & 1) == 0;
#pragma omp parallel for schedule(static) if (g.interior_nodes() >= kParallelNodes)
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          if (mask != nullptr && mask[x + std::int64_t(g.nx) * (y + std::int64_t(g.ny) * z)] != 0)
            continue;
          const std::int64_t node = g.index(x, y, z);
          // The arriving populations' slots, as set_node_state writes them (each node its own).
          for (int i = 0; i < Q; ++i) {
            T& v = even ? pop_[i][node] : pop_[opposite(i)][node - g.offset(i)];
            v = T(double(v) + weight(i) * delta);
          }
        }
  }

  NodeState node_state(int x, int y, int z) const override {
    double v[Q], m[4];
    gather(v, p_.grid.index(x, y, z));
    node_moments(v, m);
    return {m[0], {m[1], m[2], m[3]}};
  }

  double x_momentum_flux(int y) const override {
    const Grid& g = p_.grid;
    if (y < 0 || y + 1 >= g.ny) throw std::out_of_range("x_momentum_flux: no such plane");
    double sum = 0.0;
    for (int z = 0; z < g.nz; ++z)
      for (int x = 0; x < g.nx; ++x) {
        double up[Q], down[Q];
        gather(up, g.index(x, y + 1, z));
        gather(down, g.index(x, y, z));
        // Deviations f - w: the rest parts w_i c_ix cancel within each set of five directions.
        for (int i = 1; i < Q; ++i) {
          if (c[i][1] == 1) sum += c[i][0] * up[i];
          if (c[i][1] == -1) sum -= c[i][0] * down[i];
        }
      }
    return sum / (double(g.nx) * double(g.nz));
  }

  void set_node_relaxation(const std::vector<std::int64_t>& nodes, double tau) override {
    if (tau_.empty()) throw std::logic_error("set_node_relaxation needs a relaxation field first");
    if (!(tau > 0.5)) throw std::invalid_argument("relaxation field: tau must be > 1/2");
    const Grid& g = p_.grid;
    for (std::int64_t k : nodes) {
      const int x = int(k % g.nx), y = int((k / g.nx) % g.ny),
                z = int(k / (std::int64_t(g.nx) * g.ny));
      tau_[std::size_t(g.index(x, y, z))] = T(tau);
    }
  }

  const FluidParams& params() const override {
    return p_;
  }
  void save(std::vector<std::byte>& out) const override {
    const std::size_t pop = pop_.bytes(), tau = tau_.size() * sizeof(T);
    out.resize(sizeof(long) + sizeof(std::size_t) + pop + tau);
    std::byte* w = out.data();
    std::memcpy(w, &t_, sizeof(long));
    const std::size_t n_tau = tau_.size();
    std::memcpy(w + sizeof(long), &n_tau, sizeof n_tau);
    std::memcpy(w + sizeof(long) + sizeof n_tau, pop_.data(), pop);
    if (tau) std::memcpy(w + sizeof(long) + sizeof n_tau + pop, tau_.data(), tau);
  }
  void restore(const std::vector<std::byte>& in) override {
    std::size_t n_tau = 0;
    if (in.size() < sizeof(long) + sizeof n_tau)
      throw std::invalid_argument("fluid restore: not a saved state");
    std::memcpy(&n_tau, in.data() + sizeof(long), sizeof n_tau);
    const std::size_t pop = pop_.bytes();
    if (in.size() != sizeof(long) + sizeof n_tau + pop + n_tau * sizeof(T))
      throw std::invalid_argument("fluid restore: the saved state is of another box");
    std::memcpy(&t_, in.data(), sizeof(long));
    std::memcpy(pop_.data(), in.data() + sizeof(long) + sizeof n_tau, pop);
    tau_.resize(n_tau);
    if (n_tau)
      std::memcpy(tau_.data(), in.data() + sizeof(long) + sizeof n_tau + pop, n_tau * sizeof(T));
  }
  Precision precision() const override {
    return sizeof(T) == sizeof(double) ? Precision::Double : Precision::Float;
  }
  std::size_t bytes() const override {
    return pop_.bytes();
  }
  int threads() const override {
    return p_.grid.interior_nodes() >= kParallelNodes ? omp_get_max_threads() : 1;
  }

 private:
  /// The populations f_i - w_i arriving at a node at the current time, whichever half is next.
  void gather(double (&v)[Q], std::int64_t node) const {
    if ((t_ & 1) == 0)
      for (int i = 0; i < Q; ++i) v[i] = double(pop_[i][node]);
    else
      for (int i = 0; i < Q; ++i) v[i] = double(pop_[opposite(i)][node - p_.grid.offset(i)]);
  }

  /// rho and force-corrected u of one node's deviations, in double.
  void node_moments(const double (&v)[Q], double (&m)[4]) const {
    double drho = 0.0, j[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < Q; ++i) {
      drho += v[i];
      for (int a = 0; a < 3; ++a) j[a] += c[i][a] * v[i];
    }
    const double rho = 1.0 + drho;
    m[0] = rho;
    for (int a = 0; a < 3; ++a) m[1 + a] = (j[a] + 0.5 * p_.body_force[a]) / rho;
  }

  template <class Op>
  void dispatch(long n, bool force, bool node_tau) {
    if (force) {
      if (node_tau)
        steps<Op, true, true>(n);
      else
        steps<Op, true, false>(n);
    } else {
      if (node_tau)
        steps<Op, false, true>(n);
      else
        steps<Op, false, false>(n);
    }
  }

  template <class Op, bool Force, bool NodeTau>
  void steps(long n) {
    const Op op = Op::at(T(p_.tau), T(p_.trt_lambda));
    const T lambda = T(p_.trt_lambda);
    const Grid g = p_.grid;
    T* f = pop_.data();
    const std::int64_t st = pop_.stride();
    const T* tau = tau_.empty() ? nullptr : tau_.data();
    const auto& even_links = links_.after_even;
    const auto& odd_links = links_.after_odd;
    const detail::MovingPair* moving_even = moving_even_.data();
    const detail::MovingPair* moving_odd = moving_odd_.data();
    const T* moving_add = moving_add_.data();
    const std::int64_t n_moving = std::int64_t(moving_add_.size());
    T* moving_value = moving_value_.data();
    double* moving_momentum = moving_momentum_.data();
    const long t0 = t_;
    const bool parallel = g.interior_nodes() >= kParallelNodes;
    LeesEdwardsFaces<T>* shear = shear_.active() ? &shear_ : nullptr;
    const BodyForce<T> F = force_;
    const auto even_rows = [=](int r, const T* p) {
      shear->template source_row<false, Force>(p, F, r);
    };
    const auto odd_rows = [=](int r, const T* p) {
      shear->template source_row<true, Force>(p, F, r);
    };
#pragma omp parallel if (parallel)
    for (long s = 0; s < n; ++s) {
      if (((t0 + s) & 1) == 0) {
        if (shear != nullptr)
          detail::half_step<false, T, Force, NodeTau>(f, st, g, op, F, tau, lambda, even_rows);
        else
          detail::half_step<false, T, Force, NodeTau>(f, st, g, op, F, tau, lambda);
        // The faces' links and the Lees-Edwards faces write disjoint slots (a face link never
        // crosses a Lees-Edwards face): one barrier, at the end of the second.
        if (shear != nullptr) {
          detail::apply_links<false>(f, even_links.data(), std::int64_t(even_links.size()));
          shear->template apply<false>(f, t0 + s);
        } else {
          detail::apply_links(f, even_links.data(), std::int64_t(even_links.size()));
        }
        if (n_moving > 0)
          detail::apply_moving_links(f, moving_even, moving_add, n_moving, moving_value,
                                     moving_momentum);
      } else {
        if (shear != nullptr)
          detail::half_step<true, T, Force, NodeTau>(f, st, g, op, F, tau, lambda, odd_rows);
        else
          detail::half_step<true, T, Force, NodeTau>(f, st, g, op, F, tau, lambda);
        if (shear != nullptr) {
          detail::apply_links<false>(f, odd_links.data(), std::int64_t(odd_links.size()));
          shear->template apply<true>(f, t0 + s);
        } else {
          detail::apply_links(f, odd_links.data(), std::int64_t(odd_links.size()));
        }
        if (n_moving > 0)
          detail::apply_moving_links(f, moving_odd, moving_add, n_moving, moving_value,
                                     moving_momentum);
      }
    }
    t_ += n;
  }

  FluidParams p_;
  Populations<T> pop_;
  BoundaryLinks<T> links_;
  BodyForce<T> force_;
  LeesEdwardsFaces<T> shear_;  ///< inactive unless the y faces are Lees-Edwards
  std::vector<T> tau_;
  std::vector<detail::MovingPair> moving_even_, moving_odd_;  ///< per parity
  std::vector<T> moving_add_;
  std::vector<T> moving_value_;
  std::vector<double> moving_momentum_;
  std::vector<std::vector<std::array<int, 4>>>
      barrier_parts_;  ///< per part: links along +-x in a face layer
  std::vector<std::array<int, 4>> barriers_;
  const std::vector<std::uint8_t>* mask_ = nullptr;
  long t_ = 0;
};

}  // namespace

std::unique_ptr<FluidSolver> FluidSolver::create(const FluidParams& p, Precision precision) {
  if (!(p.tau > 0.5)) throw std::invalid_argument("tau must be > 1/2");
  const bool lo = p.faces.at(1, 0).kind == FaceKind::LeesEdwards,
             hi = p.faces.at(1, 1).kind == FaceKind::LeesEdwards;
  for (int a : {0, 2})
    for (int side : {0, 1})
      if (p.faces.at(a, side).kind == FaceKind::LeesEdwards)
        throw std::invalid_argument("Lees-Edwards faces must be the y faces");
  if (lo != hi) throw std::invalid_argument("Lees-Edwards faces come as the pair of y faces");
  if (lo && (!p.faces.periodic(0) || !p.faces.periodic(2) || p.grid.ny < 2))
    throw std::invalid_argument("Lees-Edwards faces need periodic x and z faces and ny >= 2");
  if (precision == Precision::Float) return std::make_unique<LatticeSolver<float>>(p);
  return std::make_unique<LatticeSolver<double>>(p);
}

}  // namespace lbfea::fluid
