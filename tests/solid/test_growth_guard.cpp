// The slow-growth check (solid_fea/coupled/growth_guard.hpp) on energy series whose behaviour is
// known: a growing oscillation stops the run, a decaying one, a steady rise to a deformed state and
// a tiny ringing below the floor, and the smooth release of two particles passing, do not. The real
// case (the inflated sphere at l_FEA = 1.5) is in tests/coupling/hard_cases.py.
#include <gtest/gtest.h>

#include <cmath>

#include "solid_fea/coupled/growth_guard.hpp"

using namespace lbfea::solid;

namespace {

/// E(t) = base(t) + a0 exp(rate t) sin(2 pi t / 80), sampled every 2 steps up to `steps`.
EnergySeries series(long steps, double a0, double rate, double (*base)(double)) {
  EnergySeries s;
  for (long t = 0; t < steps; t += 2) {
    s.step.push_back(double(t));
    s.energy.push_back(base(double(t)) + a0 * std::exp(rate * t) * std::sin(2 * M_PI * t / 80.0));
  }
  return s;
}
double flat(double) {
  return 0.0125;
}
double rising(double t) {
  return 0.0125 * (1.0 - std::exp(-t / 300.0));  // a capsule deforming to its steady shape
}

}  // namespace

TEST(GrowthGuard, AnOscillationGrowingX2PerWindowStops) {
  const GrowthSettings g;  // 250 steps, x1.5, 3 windows
  const auto s = series(1000, 1e-5, std::log(2.0) / 250.0, flat);
  const auto growth = sustained_growth(s, g, 1000);
  ASSERT_TRUE(growth.has_value());
  EXPECT_NEAR(*growth, 2.0, 0.1);  // the sampled peaks move a little window to window
}

TEST(GrowthGuard, ADecayingOscillationAndASteadyRiseDoNot) {
  const GrowthSettings g;
  EXPECT_FALSE(sustained_growth(series(1000, 1e-3, -std::log(8.0) / 250.0, flat), g, 1000));
  EXPECT_FALSE(sustained_growth(series(1000, 0.0, 0.0, rising), g, 1000));
  // Growing x1.3 per window: below growth_factor = 1.5.
  EXPECT_FALSE(sustained_growth(series(1000, 1e-4, std::log(1.3) / 250.0, flat), g, 1000));
}

// Guards the detrending: two capsules passing each other release their deformation energy along
// a smooth, accelerating decline (the capsule pair between Lees-Edwards faces, steps 4400-4750).
// Modelled here by E = 0.04 - k (t - 3500)^4: a line through each window leaves the curvature,
// which grows x2.8, x2.0, x1.65 per window (all above growth_factor 1.5, and 4 % of the energy:
// the old check stopped such a run); the parabola leaves the third derivative's share, growing
// x1.7, x1.4, x1.3 and 1e-3 of the energy, and the run goes on.
TEST(GrowthGuard, ASmoothReleaseIsATrendNotAnOscillation) {
  const GrowthSettings g;
  EnergySeries s;
  const double k = 0.02 / std::pow(1250.0, 4);
  for (long t = 0; t <= 4750; t += 10) {
    s.step.push_back(double(t));
    s.energy.push_back(t < 3500 ? 0.04 : 0.04 - k * std::pow(double(t - 3500), 4));
  }
  EXPECT_FALSE(sustained_growth(s, g, 4750));
  // Not vacuous: the residual about each window's line grows past the factor every window.
  auto line_residual = [&](long from, long to) {
    double n = 0, st = 0, se = 0, stt = 0, ste = 0;
    for (std::size_t i = 0; i < s.step.size(); ++i)
      if (s.step[i] >= double(from) && s.step[i] < double(to)) {
        n += 1, st += s.step[i], se += s.energy[i], stt += s.step[i] * s.step[i],
            ste += s.step[i] * s.energy[i];
      }
    const double b = (n * ste - st * se) / (n * stt - st * st), a = (se - b * st) / n;
    double r = 0;
    for (std::size_t i = 0; i < s.step.size(); ++i)
      if (s.step[i] >= double(from) && s.step[i] < double(to))
        r = std::max(r, std::abs(s.energy[i] - a - b * s.step[i]));
    return r;
  };
  for (long end = 4250; end <= 4750; end += 250)
    EXPECT_GT(line_residual(end - 250, end), g.factor * line_residual(end - 500, end - 250));
  EXPECT_GT(line_residual(4500, 4750), 1e-2 * 0.02);
}

TEST(GrowthGuard, GrowthBelowTheFloorWaits) {
  const GrowthSettings g;
  // x2 per window but 1e-9 of the energy at most: not yet a problem (floor 1e-3).
  EXPECT_FALSE(sustained_growth(series(1000, 1e-12, std::log(2.0) / 250.0, flat), g, 1000));
}

TEST(GrowthGuard, WindowsAreTooShortWithoutFourRows) {
  GrowthSettings g;
  g.window = 6;  // three rows per window
  EXPECT_FALSE(sustained_growth(series(1000, 1e-5, std::log(2.0) / 6.0, flat), g, 996));
}
