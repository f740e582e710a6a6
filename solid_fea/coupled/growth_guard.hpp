// The slow-growth check of a coupled run (issue 16): an explicit coupling a little past its
// added-mass or stiffness limit grows slowly (the inflated sphere at l_FEA = 1.5 and rho t = 3:
// its radial load's oscillation x2.8 every 500 steps) and would run on, unnoticed, until the volume
// or deformation guards trip long after the results are spoiled. This check stops it early.
//
// Per particle and per window of solid.growth_window steps (windows end at multiples of it, so a
// restarted run sees the same windows), the amplitude of the deformation energy's oscillation:
// the largest deviation of the particle's strain energy (particles.csv) from its least-squares
// parabola over the window (a steady approach to a deformed state, or the smooth rise and fall of
// two particles passing each other, is a trend, not an oscillation). A line was used first: the
// curvature of a pair's release after passing then read as an oscillation growing x1.5-1.6 per
// window, and the capsule pair between Lees-Edwards faces stopped at step 4750 as it separated
// (the parabola's residual stays at 4-8e-5 there, flat).
// When that amplitude grows by more than solid.growth_factor from each window to the next for
// solid.growth_windows windows in a row, and exceeds 1e-3 of the window's mean energy (a stable
// capsule in shear wobbles at up to 3.4e-4 of it as it tank-treads), the run stops with exit 3
// ("energy growth"), naming the particle, the growth per window and the step. A decaying transient
// shrinks window to window (the stable inflated sphere: x0.12-0.13 per 250 steps); rigid particles
// have no deformation energy and are skipped. Stateless: it reads the diagnostics rows, which a
// checkpoint keeps.
#pragma once

#include <optional>
#include <vector>

#include "coupling_protocol/errors/errors.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"

namespace lbfea::solid {

struct GrowthSettings {
  long window = 250;    ///< steps; 0 = off
  double factor = 1.5;  ///< smallest amplitude ratio between consecutive windows that counts
  long windows = 3;     ///< consecutive growing windows that stop the run
};

/// GrowthSettings from [solid] (growth_window, growth_factor, growth_windows); the window rounded
/// down to a multiple of `rows`, the steps between diagnostics rows, and 4 rows at least.
GrowthSettings read_growth_settings(const coupling::CaseTable& solid, long rows);

/// One particle's strain energy over time (steps ascending).
struct EnergySeries {
  std::vector<double> step, energy;
};

/// The oscillation amplitude of the series over from <= step < to (the largest deviation from its
/// least-squares parabola), or a negative value when the window holds fewer than 4 points.
double energy_oscillation(const EnergySeries& s, long from, long to);

/// The mean growth per window when the oscillation grew past the settings over the windows+1
/// windows ending at `step` and its last amplitude is above 1e-3 of the mean energy; else none.
std::optional<double> sustained_growth(const EnergySeries& s, const GrowthSettings& g, long step);

/// At a window's end (step a multiple of the window): the first particle whose energy
/// oscillation grew past the settings, as the instability to throw.
std::optional<coupling::NumericalInstability> energy_growth(const ParticleDiagnostics& d,
                                                            long particles, const GrowthSettings& g,
                                                            long step);

}  // namespace lbfea::solid
