#include "fluid_lbm/setup/approach_check.hpp"

#include <cmath>
#include <fstream>
#include <numbers>

#include "fluid_lbm/analytic/sphere_approach.hpp"

namespace lbfea::fluid {
namespace {

double norm(const std::array<double, 3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/// Bin centres, in units of the radius: from the contact cutoff's neighbourhood to one radius.
constexpr double kBins[] = {0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.07, 0.1,
                            0.14, 0.2,   0.28, 0.4,   0.5,  0.6,  0.8,  1.0};

}  // namespace

ApproachCheck::ApproachCheck(std::string kind, const std::vector<ParticleSetup>& parts,
                             double viscosity, double ny, double contact_cutoff)
    : kind_(std::move(kind)),
      radius_(parts.at(0).radius),
      speed_(norm(parts[0].velocity)),
      viscosity_(viscosity),
      ny_(ny),
      cutoff_(contact_cutoff),
      c0_(parts[0].centre),
      c1_(parts.size() > 1 ? parts[1].centre : parts[0].centre),
      u0_(parts[0].velocity),
      u1_(parts.size() > 1 ? parts[1].velocity : std::array<double, 3>{0, 0, 0}) {
  for (int a = 0; a < 3; ++a) e_[a] = u0_[a] / speed_;
}

double ApproachCheck::gap(double t) const {
  if (kind_ == "sphere_wall_approach") {
    const double y = c0_[1] + u0_[1] * t;
    return (u0_[1] < 0 ? y : ny_ - y) - radius_;
  }
  std::array<double, 3> d;
  for (int a = 0; a < 3; ++a) d[a] = (c1_[a] + u1_[a] * t) - (c0_[a] + u0_[a] * t);
  return norm(d) - 2.0 * radius_;
}

double ApproachCheck::exact(double g) const {
  const double stokes = 6.0 * std::numbers::pi * viscosity_ * radius_ * speed_;
  if (kind_ == "sphere_wall_approach")
    return stokes * analytic::sphere_plane_lambda(1.0 + g / radius_);
  return stokes * analytic::sphere_pair_lambda(1.0 + 0.5 * g / radius_);
}

void ApproachCheck::record(long t, const std::array<double, 3>& fluid,
                           const std::array<double, 3>& contact) {
  auto along = [&](const std::array<double, 3>& f) {
    return -(f[0] * e_[0] + f[1] * e_[1] + f[2] * e_[2]);
  };
  samples_.push_back(
      {t + 1, gap(double(t) + 0.5), along(fluid), gap(double(t) + 1.0), along(contact)});
}

void ApproachCheck::finish(nlohmann::json& m, const std::filesystem::path& dir) const {
  {
    std::ofstream csv(dir / "approach.csv");
    csv << "step,gap_half,fluid_force,gap,contact_force\n";
    csv.precision(10);
    for (const auto& s : samples_)
      csv << s.step << ',' << s.gap_half << ',' << s.fluid << ',' << s.gap_full << ',' << s.contact
          << '\n';
  }
  // Skip the start-up: the first R^2 / nu steps the outer flow is still forming.
  const double startup = radius_ * radius_ / viscosity_;  // R^2 / nu (rho0 = 1: nu = mu)
  struct Bin {
    double gap, fluid = 0, contact = 0;
    long nf = 0, nc = 0;
  };
  std::vector<Bin> bins;
  for (double b : kBins) bins.push_back({b * radius_});
  for (const auto& s : samples_) {
    if (double(s.step) < startup) continue;
    for (auto& b : bins) {
      if (std::abs(s.gap_half - b.gap) <= 0.1 * b.gap) {
        b.fluid += s.fluid;
        ++b.nf;
      }
      if (std::abs(s.gap_full - b.gap) <= 0.1 * b.gap) {
        b.contact += s.contact;
        ++b.nc;
      }
    }
  }
  double offset = 0.0;
  long fitted = 0;
  for (const auto& b : bins)
    if (b.nf > 0 && b.nc > 0 && b.gap >= 0.5 * radius_ && b.gap <= radius_) {
      offset += b.fluid / double(b.nf) + b.contact / double(b.nc) - exact(b.gap);
      ++fitted;
    }
  if (fitted > 0) offset /= double(fitted);
  nlohmann::json rows = nlohmann::json::array();
  double worst = 0.0;
  long in_band = 0;
  const double two_u = kind_ == "sphere_wall_approach" ? speed_ : 2.0 * speed_;
  for (const auto& b : bins) {
    if (b.nf == 0 || b.nc == 0) continue;
    const double f = b.fluid / double(b.nf), c = b.contact / double(b.nc);
    const double ref = exact(b.gap) + offset;
    const double err = (f + c - ref) / ref;
    // (3.3), Cox's leading order: 3 pi mu a^2 U_app / (2 g) between spheres, 6 pi mu a^2 U / g
    // at a wall, plus the same offset.
    const double cox = (kind_ == "sphere_wall_approach" ? 6.0 : 1.5) * std::numbers::pi *
                           viscosity_ * radius_ * radius_ * two_u / b.gap +
                       offset;
    rows.push_back({b.gap, f, c, f + c, ref, cox, err, b.nf});
    if (b.gap > cutoff_ * 1.1 && b.gap < 0.5 * radius_) {
      worst = std::max(worst, std::abs(err));
      ++in_band;
    }
  }
  m["analytic"] = kind_;
  m["approach_columns"] = {"gap",       "fluid_force",       "contact_force",  "total_force",
                           "reference", "cox_leading_order", "relative_error", "samples"};
  m["approach"] = rows;
  m["wall_offset"] = offset;
  m["wall_offset_bins"] = fitted;
  // (3.3)'s C_wall: the offset over 2 rho nu lambda^-1 U_app, lambda = 1/a.
  m["c_wall"] = offset / (2.0 * viscosity_ * radius_ * two_u);
  m["bins_in_band"] = in_band;
  m["relative_error"] = in_band > 0 ? nlohmann::json(worst) : nlohmann::json(nullptr);
  m["reference_meaning"] =
      "exact Stokes resistance (Brenner 1961 series) + the constant offset fitted over R/2 <= gap "
      "<= R; relative_error = max |total - reference| / reference over g_c < gap < R/2";
}

}  // namespace lbfea::fluid
