// The force against the gap as particles close at constant speed: paper 3.4 (figure 9, two equal
// spheres in a channel, analytic = "approaching_spheres") and its wall counterpart (one sphere
// closing on the y_low or y_high wall, analytic = "sphere_wall_approach").
//
// Each step gives the force on particle 0 along its motion, resisting it (positive when the gap
// closes): the fluid's link forces at t + 1/2, binned by the gap at t + 1/2, and the near-contact
// force at t + 1, binned by the gap at t + 1. The gap is that of the ideal spheres (the prescribed
// centres less the radii), g* of (3.3), not the link-wise one. Bins are 10 % wide about fixed gaps.
// Reference: the exact Stokes resistance, Brenner's (1961) series (analytic/sphere_approach.hpp):
// F = 6 pi mu a U lambda, U the particle's speed, plus a constant: the box's walls and periodic
// images add to the drag a part that does not depend on the gap (C_wall of (3.3)), taken as the
// mean of measured - exact over the bins with R/2 <= gap <= R. relative_error is the largest
// |measured - reference| / reference over the bins with g_c < gap < R/2 (the target band;
// below g_c the model turns to contact and (3.3) no longer applies, as the paper says).
// The whole series goes to approach.csv (step, gap, fluid force, gap at t + 1, contact force).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fluid_lbm/particle/prescribed_particle.hpp"
#include "fluid_lbm/setup/particle_case.hpp"

namespace lbfea::fluid {

class ApproachCheck {
 public:
  /// `wall_side` for the wall case: 0 (y_low, plane y = 0) or 1 (y_high, y = ny).
  ApproachCheck(std::string kind, const std::vector<ParticleSetup>& parts, double viscosity,
                double ny, double contact_cutoff);
  /// One step t -> t + 1: particle 0's fluid force (t + 1/2) and near-contact force (t + 1).
  void record(long t, const std::array<double, 3>& fluid, const std::array<double, 3>& contact);
  /// The table and its errors into `m`; the series into dir/approach.csv.
  void finish(nlohmann::json& m, const std::filesystem::path& dir) const;

  /// The ideal gap at time t (lattice steps).
  double gap(double t) const;
  /// The exact unbounded resistance at gap g (the force on particle 0).
  double exact(double g) const;

 private:
  std::string kind_;
  double radius_, speed_, viscosity_, ny_, cutoff_;
  std::array<double, 3> c0_, c1_, u0_, u1_, e_;
  struct Sample {
    long step;
    double gap_half, fluid, gap_full, contact;
  };
  std::vector<Sample> samples_;
};

}  // namespace lbfea::fluid
