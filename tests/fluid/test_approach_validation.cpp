// Paper 3.4, figure 9, as CI can afford it: bin/lbfea-fluid on cases/approaching_spheres.toml
// (R = 10, l_FEA = 2, walls 70 apart) at six positions of the pair in the lattice, the mean force
// against the exact two-sphere resistance plus C_wall over g_c < gap < R/2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fluid_executable.hpp"

namespace {
using lbfea::fluid::test::kCases;

/// One run with the pair shifted by `along` on the line of centres and (dy, dz) across it; the
/// summary's rows (gap, fluid, near contact, total, reference, Cox, error, samples).
nlohmann::json approach_rows(double along, double dy, double dz) {
  char name[96], centres[256];
  std::snprintf(name, sizeof name, "approach_%.3f_%.2f_%.2f", along, dy, dz);
  const auto out = lbfea::fluid::test::fresh_dir(name);
  std::snprintf(centres, sizeof centres,
                " --set 'fluid.particle[0].centre=[%.4f,%.4f,%.4f]'"
                " --set 'fluid.particle[1].centre=[%.4f,%.4f,%.4f]'",
                31.5 + along, 35.0 + dy, 35.0 + dz, 68.5 + along, 35.0 + dy, 35.0 + dz);
  const std::string args =
      (kCases / "approaching_spheres.toml").string() + centres + " --out " + out.string();
  EXPECT_EQ(lbfea::fluid::test::run_fluid(args), 0) << args;
  const auto rows = lbfea::fluid::test::summary(out)["metrics"]["approach"];
  std::filesystem::remove_all(out);
  return rows;
}
}  // namespace

// Below one lattice unit the force of any one run depends on where the pair sits in the lattice
// (up to 29 % off at l_FEA = 2): whether a node plane lies in the gap and whether a lattice line
// runs through the closest points. The figure's comparison is the mean over positions
// (scripts/validate-approach: 32 of them, within 3.5 %, docs/validation/approach_table.md). Here
// six: along the line of centres 0.125 and 0.375 (the gap's midplane is a mirror plane, so these
// stand for 0.625 and 0.875 too), across it the line between four lattice lines, on one, and
// between two (weighted twice: it stands for the (0, 0.5) shift too, which only the y walls tell
// apart). Bound: the 5 % over g_c < gap < R/2. Measured on these six: 4.1 % (at gap 0.5);
// with (2.16)'s force along the unit link instead of the lattice vector, the reading the figure
// decided against (coupling_protocol/contact/near_contact.hpp), 7.8 % (from that reading's
// validation runs at these positions, its (0, 0.5) run for one of the two (0.5, 0) weights): this
// test tells them apart. Above one lattice unit the lattice resolves the gap: within 1.5 %
// (measured 0.9 %).
TEST(ApproachValidation, MeanOverLatticePositionsIsWithinFivePercentOfTheExactForce) {
  struct Position {
    double along, dy, dz, weight;
  };
  const std::vector<Position> positions{{0.125, 0.0, 0.0, 1.0}, {0.125, 0.5, 0.5, 1.0},
                                        {0.125, 0.5, 0.0, 2.0}, {0.375, 0.0, 0.0, 1.0},
                                        {0.375, 0.5, 0.5, 1.0}, {0.375, 0.5, 0.0, 2.0}};
  std::map<double, double> sum, reference;
  std::map<double, int> count;
  double weights = 0.0;
  for (const Position& p : positions) {
    for (const auto& row : approach_rows(p.along, p.dy, p.dz)) {
      const double gap = row[0];
      sum[gap] += p.weight * row[3].get<double>();
      reference[gap] = row[4];
      ++count[gap];
    }
    weights += p.weight;
  }
  const double R = 10.0, g_c = 0.02 * R;
  int in_band = 0;
  for (const auto& [gap, total] : sum) {
    ASSERT_EQ(count[gap], int(positions.size())) << "gap " << gap << " missing from a run";
    const double mean = total / weights, err = (mean - reference[gap]) / reference[gap];
    std::printf("gap %5.3f  mean force %.4f  reference %.4f  error %+.3f\n", gap, mean,
                reference[gap], err);
    if (gap > 1.1 * g_c && gap < 0.5 * R) {
      ++in_band;
      EXPECT_LT(std::abs(err), gap < 1.0 ? 0.05 : 0.015) << "gap " << gap;
    }
  }
  EXPECT_GE(in_band, 8);
}
