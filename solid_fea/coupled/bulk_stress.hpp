// The bulk stress of a sheared suspension (paper 3.5; Batchelor 1970) from the particles'
// stresslets, and the relative viscosity it gives:
//   Sigma = -p I + 2 mu <E> + (1/V) sum_p S_p,   mu_r = Sigma_12 / (mu gammadot)
// (bulk_stress.csv also holds the suspension's mean deformation and orientation order per step,
// see BulkStressRow)
//         = 1 + sum_p S12_p / (mu gammadot V),
// with <E12> = gammadot / 2 the box-mean strain rate, V the box volume (lattice units) and S_p
// the stresslet (3.4) of particles.csv (membranes with their interior viscosity counted,
// particle_diagnostics.hpp). Between moving walls <E12> is exact: the mean of du/dy over the gap
// is (U_high - U_low) / ny whatever the particles do.
//
// The same bulk stress is what the walls carry: in a steady state the x-momentum flux through
// every plane y = const is the same, and the volume average of sigma_xy (particles included) is
// that flux, so the fluid's wall_stress.csv (momentum through the planes next to the walls,
// fluid_lbm/coupled/wall_stress.hpp) checks this from another code path.
//
// Uncertainty: the rows of the averaging window are cut into kBlocks consecutive blocks and the
// standard error is that of the block means (Flyvbjerg & Petersen 1989); it is honest only when a
// block is longer than the correlation time, which the summary lets a reader judge (block count
// and length in strain units).
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"

namespace lbfea::solid {

struct BulkStressRow {
  long step = 0;
  double strain = 0.0;   ///< gammadot t
  double sum_S12 = 0.0;  ///< sum over particles of S12 (lattice units)
  double sigma12 = 0.0;  ///< mu gammadot + sum_S12 / V
  double mu_r = 0.0;     ///< sigma12 / (mu gammadot)
  // The suspension's shape, over its closed particles (membranes, cells, solids; not an
  // oscillator's plate): the mean Taylor deformation D = (L - B)/(L + B) in the flow-shear plane
  // and the in-plane orientation order <cos 2 theta>, theta the inclination of each particle's long
  // axis to the flow (1: all along the flow, -1: all along the shear direction, 0: no order).
  // A particle without a long axis (D at most kNoLongAxis: a sphere, rigid or at rest) has no
  // inclination (its "long axis" is its mesh's round-off), so it is left out of the order, which
  // is NaN (null in the summary) when no particle has one; the cubic array of rigid spheres read
  // -0.5 before, from the round-off of an exactly isotropic mesh.
  double mean_D = 0.0;
  double orientation_order = 0.0;
  long particles = 0;  ///< closed particles in the means
};

struct BlockAverage {
  double mean = 0.0, standard_error = 0.0;
  int blocks = 0;
  long samples = 0;
};

inline constexpr int kBlocks = 8;
/// Below this Taylor D a particle has no long axis (a capsule at Ca = 0.01 has D of 1e-2).
inline constexpr double kNoLongAxis = 1e-6;

/// One row per diagnostics step (every particle's row of that step summed). Needs a shear rate.
std::vector<BulkStressRow> bulk_stress_series(const std::vector<ParticleRow>& rows,
                                              const coupling::protocol::FlowScales& flow);
/// Mean and block-averaging standard error of v (blocks <= v.size(); none: NaN mean).
BlockAverage block_average(const std::vector<double>& v, int blocks);
/// bulk_stress.csv (atomically).
void write_bulk_stress_csv(const std::filesystem::path& file,
                           const std::vector<BulkStressRow>& series);
/// The summary's bulk_stress block: mu_r and Sigma_12 averaged over rows with step >= from.
nlohmann::json bulk_stress_report(const std::vector<BulkStressRow>& series, long from,
                                  const coupling::protocol::FlowScales& flow);

}  // namespace lbfea::solid
