#include "fluid_lbm/boundary/lees_edwards.hpp"

#include "coupling_protocol/interface/flow_scales.hpp"

#include <cmath>

namespace lbfea::fluid {

using namespace d3q19;

double lees_edwards_offset(double velocity, long t, int nx) {
  return coupling::protocol::lees_edwards_offset(velocity, t, long(nx));
}

std::array<double, 4> interpolation_weights(double s, bool cubic) {
  if (!cubic) return {0.0, 1.0 - s, s, 0.0};
  // Lagrange through the nodes -1, 0, 1, 2 at s in [0, 1); the weights sum to one.
  return {-s * (s - 1.0) * (s - 2.0) / 6.0, (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
          -(s + 1.0) * s * (s - 2.0) / 2.0, (s + 1.0) * s * (s - 1.0) / 6.0};
}

template <class T>
LeesEdwardsFaces<T>::LeesEdwardsFaces(const Grid& g, std::int64_t stride, double velocity,
                                      double offset_velocity,
                                      LeesEdwardsInterpolation interpolation)
    : g_(g),
      st_(stride),
      velocity_(velocity),
      offset_velocity_(offset_velocity),
      active_(true),
      cubic_(interpolation == LeesEdwardsInterpolation::Cubic) {
  // Side 0: leaving through y_high (c_y = +1) into y = 0, from the image below (-Delta, -U).
  // Side 1: leaving through y_low (c_y = -1) into y = ny - 1, from the image above (+Delta, +U).
  for (int s = 0; s < 2; ++s) {
    Side& side = side_[std::size_t(s)];
    const int cy = s == 0 ? 1 : -1;
    side.source_y = s == 0 ? g.ny - 1 : 0;
    side.dest_y = s == 0 ? 0 : g.ny - 1;
    side.shift_sign = s == 0 ? 1.0 : -1.0;
    side.velocity = s == 0 ? -velocity : velocity;
    int k = 0;
    for (int i = 1; i < Q; ++i)
      if (c[i][1] == cy) side.dir[std::size_t(k++)] = i;
  }
  buffer_.assign(2 * kCrossing * std::size_t(g.nz) * row_length(), 0.0);
  barrier_.assign(2 * std::size_t(g.nz) * std::size_t(g.nx), 0);
  row_barriers_.assign(2 * std::size_t(g.nz), 0);
}

template <class T>
bool LeesEdwardsFaces<T>::nearer_on_my_side(int s, int x, int z, int zs, int n1, int n2,
                                            double frac) const {
  // True: take n1. With the inside flags, the one on the destination's side of the surface.
  if (inside_ != nullptr) {
    const auto at = [&](int xx, int y, int zz) {
      return (*inside_)[std::size_t(xx) +
                        std::size_t(g_.nx) * (std::size_t(y) + std::size_t(g_.ny) * zz)] != 0;
    };
    const bool mine = at(x, side_[std::size_t(s)].dest_y, z);
    const bool a = at(n1, side_[std::size_t(s)].source_y, zs) == mine,
               b = at(n2, side_[std::size_t(s)].source_y, zs) == mine;
    if (a != b) return a;
  }
  return frac < 0.5;
}

template <class T>
void LeesEdwardsFaces<T>::set_barriers(std::span<const std::array<int, 4>> links) {
  for (std::size_t k : barriers_set_) barrier_[k] = 0;
  barriers_set_.clear();
  std::fill(row_barriers_.begin(), row_barriers_.end(), 0);
  const int nx = g_.nx;
  for (const auto& [x, y, z, dir] : links) {
    const int s = y == side_[0].source_y ? 0 : 1;         // whose source layer
    const int b = c[dir][0] > 0 ? x : (x - 1 + nx) % nx;  // between b and b + 1
    const std::size_t k = barrier_at(s, z, b);
    if (barrier_[k] != 0) continue;
    barrier_[k] = 1;
    barriers_set_.push_back(k);
    ++row_barriers_[std::size_t(s) * std::size_t(g_.nz) + std::size_t(z)];
  }
}

template <class T>
template <bool Odd, bool Force>
void LeesEdwardsFaces<T>::transform_sources(const T* f, const BodyForce<T>& F, int s, int z) {
  const Side& side = side_[std::size_t(s)];
  const double V = side.velocity;
  for (int x = 0; x < g_.nx; ++x) {
    const std::int64_t node = g_.index(x, side.source_y, z);
    // The node's post-collision populations (deviations f*_j - w_j), wherever this half left them.
    double p[Q];
    for (int j = 0; j < Q; ++j)
      p[j] = Odd ? double(f[std::int64_t(j) * st_ + node + g_.offset(j)])
                 : double(f[std::int64_t(opposite(j)) * st_ + node]);
    double drho = 0.0, j_[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < Q; ++j) {
      drho += p[j];
      for (int a = 0; a < 3; ++a) j_[a] += c[j][a] * p[j];
    }
    const double rho = 1.0 + drho;
    // The collision conserves mass and adds F to the momentum (BGK and TRT with Guo's source), so
    // the velocity it used is (j* - F/2) / rho.
    double u[3];
    const double half_force[3] = {Force ? 0.5 * double(F.fx) : 0.0,
                                  Force ? 0.5 * double(F.fy) : 0.0,
                                  Force ? 0.5 * double(F.fz) : 0.0};
    for (int a = 0; a < 3; ++a) u[a] = (j_[a] - half_force[a]) / rho;
    for (int k = 0; k < kCrossing; ++k) {
      const int i = side.dir[std::size_t(k)];
      const double cu = c[i][0] * u[0] + c[i][1] * u[1] + c[i][2] * u[2], cV = c[i][0] * V;
      // f_eq(rho, u + V e_x) - f_eq(rho, u) of (2.2).
      const double dfeq =
          weight(i) * rho * (3.0 * cV + 4.5 * cV * (2.0 * cu + cV) - 1.5 * V * (2.0 * u[0] + V));
      buffer_[plane(s, k, z) + std::size_t(x) + 1] = p[i] + dfeq;
    }
  }
  if (mask_ != nullptr) fill_solid_sources(s, z);
  // The second copy and the wrap: row[j] = value at (j - 1) mod nx.
  const std::size_t nx = std::size_t(g_.nx), n = row_length();
  for (int k = 0; k < kCrossing; ++k) {
    double* row = buffer_.data() + plane(s, k, z);
    for (std::size_t j = nx + 1; j < n; ++j) row[j] = row[(j - 1) % nx + 1];
    row[0] = row[nx];
  }
}

template <class T>
void LeesEdwardsFaces<T>::fill_solid_sources(int s, int z) {
  const int nx = g_.nx, y = side_[std::size_t(s)].source_y;
  const std::uint8_t* m =
      mask_->data() + std::size_t(nx) * (std::size_t(y) + std::size_t(g_.ny) * z);
  // One pass over the row's mask: most rows hold no solid node and cost nothing more.
  int fluid = -1, masked = 0;  // a fluid node of the row, to start the periodic scan from
  for (int x = 0; x < nx; ++x) {
    if (m[x] != 0)
      ++masked;
    else if (fluid < 0)
      fluid = x;
  }
  if (masked == 0 || fluid < 0) return;  // no solid here, or no fluid to send from
  for (int k = 0; k < kCrossing; ++k) {
    double* row = buffer_.data() + plane(s, k, z) + 1;  // row[x] holds x
    // Runs of masked nodes between fluid nodes a (before) and b (after), periodic along x.
    int a = fluid;
    for (int step = 1; step <= nx; ++step) {
      const int x = (fluid + step) % nx;
      if (m[x] != 0) continue;
      const int gap = (x - a + nx) % nx;  // b = x
      for (int j = 1; j < gap; ++j) {
        const double t = double(j) / double(gap);
        row[(a + j) % nx] = (1.0 - t) * row[a] + t * row[x];
      }
      a = x;
    }
  }
}

template <class T>
template <bool Odd>
void LeesEdwardsFaces<T>::write_destinations(T* f, int s, int z, double delta) {
  const Side& side = side_[std::size_t(s)];
  const int nx = g_.nx, nz = g_.nz;
  for (int k = 0; k < kCrossing; ++k) {
    const int i = side.dir[std::size_t(k)];
    const int zs = ((z - c[i][2]) % nz + nz) % nz;
    const double* row = buffer_.data() + plane(s, k, zs);
    // x_s = x - c_x + sign Delta = x + shift; shift split into a whole part and a fraction.
    const double shift = side.shift_sign * delta - double(c[i][0]);
    const double whole = std::floor(shift);
    const double frac = shift - whole;
    const std::array<double, 4> w = interpolation_weights(frac, cubic_);
    const int m0 = ((int(whole) % nx) + nx) % nx;
    const bool barriers = row_barriers_[std::size_t(s) * std::size_t(nz) + std::size_t(zs)] > 0;
    const std::uint8_t* wall = barrier_.data() + barrier_at(s, zs, 0);
    for (int x = 0; x < nx; ++x) {
      // The stencil m - 1 .. m + 2 around m = x + m0: row[x + m0 + q] holds (x + m0 + q - 1) mod
      // nx.
      const double* r = row + x + m0;
      double v = w[0] * r[0] + w[1] * r[1] + w[2] * r[2] + w[3] * r[3];
      if (barriers) {
        // A surface between stencil nodes (set_barriers): not across it.
        const int n0 = (x + m0 - 1 + nx) % nx, n1 = (n0 + 1) % nx, n2 = (n1 + 1) % nx;
        if (wall[n1] != 0)
          v = nearer_on_my_side(s, x, z, zs, n1, n2, frac) ? r[1] : r[2];
        else if (wall[n0] != 0 || wall[n2] != 0)
          v = (1.0 - frac) * r[1] + frac * r[2];
      }
      const std::int64_t d = g_.index(x, side.dest_y, z);
      // Even: the odd half gathers direction i at d from slot opposite(i) of d - c_i (a ghost);
      // odd: the next even half reads slot i of d.
      const std::int64_t slot =
          Odd ? std::int64_t(i) * st_ + d : std::int64_t(opposite(i)) * st_ + d - g_.offset(i);
      f[slot] = T(v);
    }
  }
}

template <class T>
template <bool Odd>
void LeesEdwardsFaces<T>::apply(T* f, long t) {
  const int rows = 2 * g_.nz;
  const double delta = lees_edwards_offset(offset_velocity_, t, g_.nx);
#pragma omp for schedule(static)
  for (int r = 0; r < rows; ++r) write_destinations<Odd>(f, r / g_.nz, r % g_.nz, delta);
}

#define LBFEA_LEES_EDWARDS(T)                                                                      \
  template class LeesEdwardsFaces<T>;                                                              \
  template void LeesEdwardsFaces<T>::apply<false>(T*, long);                                       \
  template void LeesEdwardsFaces<T>::apply<true>(T*, long);                                        \
  template void LeesEdwardsFaces<T>::transform_sources<false, false>(                              \
      const T*, const BodyForce<T>&, int, int);                                                    \
  template void LeesEdwardsFaces<T>::transform_sources<false, true>(const T*, const BodyForce<T>&, \
                                                                    int, int);                     \
  template void LeesEdwardsFaces<T>::transform_sources<true, false>(const T*, const BodyForce<T>&, \
                                                                    int, int);                     \
  template void LeesEdwardsFaces<T>::transform_sources<true, true>(const T*, const BodyForce<T>&,  \
                                                                   int, int);
LBFEA_LEES_EDWARDS(double)
LBFEA_LEES_EDWARDS(float)
#undef LBFEA_LEES_EDWARDS

}  // namespace lbfea::fluid
