#include "solid_fea/coupled/cubic_array_reference.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace lbfea::solid {

namespace {

struct Point {
  double phi, beta, uncertainty;
};

// docs/validation/cubic_array_reference.md, "beta" table: phi, beta_diss at the finest level,
// uncertainty (scripts/reference-cubic-array and --near-packing, 2026-12-22).
constexpr std::array<Point, 9> kTable{{{0.005, 1.01246, 9.5e-6},
                                       {0.05, 1.12171, 4.9e-5},
                                       {0.1, 1.24147, 1.1e-4},
                                       {0.2, 1.49721, 3.2e-4},
                                       {0.3, 1.81804, 6.3e-4},
                                       {0.4, 2.31261, 2.1e-3},
                                       {0.45, 2.73928, 3.8e-3},
                                       {0.47, 2.99866, 5.1e-3},
                                       {0.5, 3.66421, 7.2e-3}}};

/// The parabola through points i, i + 1, i + 2 at phi.
double parabola(std::size_t i, double phi) {
  double s = 0.0;
  for (std::size_t j = i; j < i + 3; ++j) {
    double w = 1.0;
    for (std::size_t k = i; k < i + 3; ++k)
      if (k != j) w *= (phi - kTable[k].phi) / (kTable[j].phi - kTable[k].phi);
    s += w * kTable[j].beta;
  }
  return s;
}

}  // namespace

std::optional<CubicArrayBeta> cubic_array_beta(double phi) {
  constexpr double tol = 1e-9;
  if (!(phi >= kTable.front().phi - tol && phi <= kTable.back().phi + tol)) return std::nullopt;
  for (const Point& p : kTable)
    if (std::abs(phi - p.phi) <= tol) return CubicArrayBeta{p.beta, p.uncertainty};
  std::size_t i = 0;
  while (kTable[i + 1].phi < phi) ++i;
  const Point &a = kTable[i], &b = kTable[i + 1];
  const double f = (phi - a.phi) / (b.phi - a.phi);
  const double linear = a.beta + f * (b.beta - a.beta);
  const std::size_t first = std::min(i, kTable.size() - 3);
  return CubicArrayBeta{
      linear, std::max(a.uncertainty, b.uncertainty) + std::abs(parabola(first, phi) - linear)};
}

}  // namespace lbfea::solid
