#include "solid_fea/coupled/growth_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace lbfea::solid {

GrowthSettings read_growth_settings(const coupling::CaseTable& s, long rows) {
  const long w = long(s.integer("growth_window"));
  return {w > 0 ? std::max(4 * rows, rows * (w / rows)) : 0, s.real("growth_factor"),
          long(s.integer("growth_windows"))};
}

namespace {

/// Oscillations below this fraction of the mean energy do not count yet: a stable capsule in
/// shear rings at up to 3.4e-4 of its energy once deformed (cases/capsule_shear.toml,
/// tank-treading through the mesh); the unstable sphere of the header is at 3.9e-3 and 9.5e-3
/// of its energy the two windows before it is stopped (2.6e-2 then).
constexpr double kFloor = 1e-3;

/// Particle p's rows with step >= from (rows are appended in step order: read from the end).
EnergySeries series_of(const ParticleDiagnostics& d, long p, long from) {
  EnergySeries s;
  const std::vector<ParticleRow>& rows = d.rows();
  for (auto it = rows.rbegin(); it != rows.rend() && it->step >= from; ++it)
    if (it->particle == p) {
      s.step.push_back(double(it->step));
      s.energy.push_back(it->strain_energy);
    }
  std::reverse(s.step.begin(), s.step.end());
  std::reverse(s.energy.begin(), s.energy.end());
  return s;
}

}  // namespace

double energy_oscillation(const EnergySeries& s, long from, long to) {
  std::vector<double> t, e;
  for (std::size_t i = 0; i < s.step.size(); ++i)
    if (s.step[i] >= double(from) && s.step[i] < double(to)) {
      t.push_back(s.step[i] - double(from));
      e.push_back(s.energy[i]);
    }
  if (t.size() < 4) return -1.0;
  // Least-squares parabola in the window's centred, scaled time (well conditioned for any window).
  const double mid = 0.5 * (t.front() + t.back()),
               half = std::max(0.5 * (t.back() - t.front()), 1.0);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double x = (t[i] - mid) / half;
    const Eigen::Vector3d phi(1.0, x, x * x);
    A += phi * phi.transpose();
    b += phi * e[i];
  }
  const Eigen::Vector3d c = A.ldlt().solve(b);
  double amp = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double x = (t[i] - mid) / half;
    amp = std::max(amp, std::abs(e[i] - (c[0] + c[1] * x + c[2] * x * x)));
  }
  return amp;
}

std::optional<double> sustained_growth(const EnergySeries& s, const GrowthSettings& g, long step) {
  const long w = g.window;
  std::vector<double> amp;  // oldest first: windows+1 windows ending at `step`
  for (long k = g.windows; k >= 0; --k)
    amp.push_back(energy_oscillation(s, step - (k + 1) * w, step - k * w));
  double product = 1.0;
  for (std::size_t i = 1; i < amp.size(); ++i) {
    if (!(amp[i - 1] > 0 && amp[i] > g.factor * amp[i - 1])) return std::nullopt;
    product *= amp[i] / amp[i - 1];
  }
  double mean = 0;
  long n = 0;
  for (std::size_t i = 0; i < s.step.size(); ++i)
    if (s.step[i] >= double(step - w) && s.step[i] < double(step)) {
      mean += s.energy[i];
      ++n;
    }
  if (n == 0 || amp.back() <= kFloor * std::abs(mean / double(n))) return std::nullopt;
  return std::pow(product, 1.0 / double(g.windows));
}

std::optional<coupling::NumericalInstability> energy_growth(const ParticleDiagnostics& d,
                                                            long particles, const GrowthSettings& g,
                                                            long step) {
  const long w = g.window;
  if (w <= 0 || step % w != 0 || step < (g.windows + 1) * w) return std::nullopt;
  for (long p = 0; p < particles; ++p) {
    const EnergySeries s = series_of(d, p, step - (g.windows + 1) * w);
    const std::optional<double> per_window = sustained_growth(s, g, step);
    if (!per_window) continue;
    char detail[400];
    std::snprintf(detail, sizeof detail,
                  "the oscillation of its deformation energy grew x%.3g per %ld steps (x%.3g per "
                  "500) for %ld windows in a row, to %.3g (solid.growth_factor = %g): a slowly "
                  "unstable coupling; raise solid.type.rho, soften or coarsen the particle, or use "
                  "coupling.scheme = \"iterated\" (README: coupling stability)",
                  *per_window, w, std::pow(*per_window, 500.0 / double(w)), g.windows,
                  energy_oscillation(s, step - w, step), g.factor);
    return coupling::NumericalInstability("energy growth", step, "particle " + std::to_string(p),
                                          detail);
  }
  return std::nullopt;
}

}  // namespace lbfea::solid
