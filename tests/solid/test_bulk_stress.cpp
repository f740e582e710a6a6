// The bulk stress of section 3.5 as solid_fea/coupled/bulk_stress.hpp computes it from the
// stresslets of particles.csv: the sum over particles per step, the definition of mu_r, and the
// block-averaging error. Values are built by hand so each expectation is exact arithmetic.
#include <gtest/gtest.h>

#include <cmath>

#include "solid_fea/coupled/bulk_stress.hpp"

using namespace lbfea::solid;

namespace {
ParticleRow row(long step, long particle, double s12) {
  ParticleRow r;
  r.step = step;
  r.particle = particle;
  r.stresslet(0, 1) = r.stresslet(1, 0) = s12;
  return r;
}
/// A closed particle's row with a shape: Taylor D and inclination in the shear plane.
ParticleRow cell(long step, long p, double D, double deg) {
  ParticleRow r = row(step, p, 0.0);
  r.area = 100.0;
  r.D = D;
  r.inclination_deg = deg;
  return r;
}
lbfea::coupling::protocol::FlowScales box40() {
  lbfea::coupling::protocol::FlowScales flow;
  flow.viscosity = 0.1;
  flow.shear_rate = 1e-3;
  flow.nx = flow.ny = flow.nz = 40;
  return flow;
}
}  // namespace

// Two particles at two steps: the rows of a step are summed, Sigma_12 = mu gammadot + sum / V and
// mu_r = Sigma_12 / (mu gammadot) (Einstein's check: S12 = (5/6) pi mu D^3 gammadot / 2 for each of
// n spheres gives mu_r = 1 + (5/2) phi).
TEST(BulkStress, SumsTheParticlesOfAStepAndGivesEinsteinForDiluteSpheres) {
  lbfea::coupling::protocol::FlowScales flow;
  flow.viscosity = 0.1;
  flow.shear_rate = 1e-3;
  flow.nx = flow.ny = flow.nz = 40;
  const double D = 6.0, V = 64000.0;
  const double s = 5.0 / 6.0 * M_PI * flow.viscosity * D * D * D * flow.shear_rate / 2.0;
  const std::vector<ParticleRow> rows = {row(10, 0, s), row(10, 1, s), row(20, 0, s),
                                         row(20, 1, 0.5 * s)};
  const auto series = bulk_stress_series(rows, flow);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].step, 10);
  EXPECT_DOUBLE_EQ(series[0].strain, 0.01);
  EXPECT_DOUBLE_EQ(series[0].sum_S12, 2.0 * s);
  const double phi = 2.0 * M_PI / 6.0 * D * D * D / V;
  EXPECT_NEAR(series[0].mu_r, 1.0 + 2.5 * phi, 1e-14);
  EXPECT_NEAR(series[1].mu_r, 1.0 + 2.5 * phi * 0.75, 1e-14);
  EXPECT_NEAR(series[0].sigma12, flow.viscosity * flow.shear_rate * series[0].mu_r, 1e-18);
}

// The suspension's shape per step, over its closed particles (area > 0; an open plate is left
// out): two cells with D = 0.1 and 0.3 inclined at 0 and 30 degrees give mean D 0.2 and
// <cos 2 theta> = (1 + 0.5) / 2 = 0.75; at the next step, inclined at 45 and -45 degrees,
// order 0; the open plate's row changes neither.
TEST(BulkStress, MeanDeformationAndOrientationOrderOverTheClosedParticles) {
  const auto flow = box40();
  ParticleRow plate = row(10, 2, 0.0);
  plate.D = 0.9;
  plate.inclination_deg = 90.0;
  const std::vector<ParticleRow> rows = {cell(10, 0, 0.1, 0.0), cell(10, 1, 0.3, 30.0), plate,
                                         cell(20, 0, 0.2, 45.0), cell(20, 1, 0.2, -45.0)};
  const auto series = bulk_stress_series(rows, flow);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].particles, 2);
  EXPECT_NEAR(series[0].mean_D, 0.2, 1e-15);
  EXPECT_NEAR(series[0].orientation_order, 0.75, 1e-15);
  EXPECT_NEAR(series[1].mean_D, 0.2, 1e-15);
  EXPECT_NEAR(series[1].orientation_order, 0.0, 1e-15);
}

// A particle without a long axis (D at most kNoLongAxis, a sphere: its inclination is its mesh's
// round-off) is left out of the order but not of the mean D: a capsule at 30 degrees beside a
// sphere "inclined" at 90 gives 0.5, not (0.5 - 1) / 2; spheres alone give no order (NaN), where
// the held cubic array of rigid spheres read -0.5 before.
TEST(BulkStress, ASphereHasNoOrientation) {
  const auto flow = box40();
  const std::vector<ParticleRow> rows = {cell(10, 0, 0.1, 30.0), cell(10, 1, 8e-17, 90.0),
                                         cell(20, 0, 8e-17, 60.0), cell(20, 1, 0.0, 90.0)};
  const auto series = bulk_stress_series(rows, flow);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].particles, 2);
  EXPECT_NEAR(series[0].mean_D, 0.05, 1e-15);
  EXPECT_NEAR(series[0].orientation_order, 0.5, 1e-15);
  EXPECT_TRUE(std::isnan(series[1].orientation_order));
}

// Block averaging: eight blocks of two whose means are 0..7 have mean 3.5 and a standard error of
// sqrt(var / 8), var = 6 (the sample variance of 0..7); a remainder at the start is left out of
// the error but kept in the mean; a single sample has no error (NaN).
TEST(BulkStress, BlockAverageIsTheStandardErrorOfBlockMeans) {
  std::vector<double> v;
  for (int k = 0; k < 8; ++k) {
    v.push_back(k - 0.25);
    v.push_back(k + 0.25);
  }
  BlockAverage a = block_average(v, 8);
  EXPECT_DOUBLE_EQ(a.mean, 3.5);
  EXPECT_NEAR(a.standard_error, std::sqrt(6.0 / 8.0), 1e-14);
  EXPECT_EQ(a.blocks, 8);
  v.insert(v.begin(), 3.5);  // one extra sample: the blocks are the last 16
  a = block_average(v, 8);
  EXPECT_DOUBLE_EQ(a.mean, 3.5);
  EXPECT_NEAR(a.standard_error, std::sqrt(6.0 / 8.0), 1e-14);
  EXPECT_TRUE(std::isnan(block_average({1.0}, 8).standard_error));
}
