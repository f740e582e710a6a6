// Per-particle diagnostics of a coupled run and their file, particles.csv (paper sections 3.2-3.5):
// each row holds one particle at one step: centroid, velocity (momentum / mass), spin
// (least-squares fit of v - V = w x (x - c) over the surface nodes), the fluid's force, enclosed
// volume and area, Taylor deformation and inclination in the x-y shear plane, mean radius and the
// outward radial load, the stresslet (3.4) and the strain energy. Averages over a window feed
// summary.json and the verification studies.
//
// The stresslet's velocity term depends on what lies inside the surface (Batchelor 1970; Rallison
// 1984 for a drop): the link sum of a membrane is the net traction of both sides, so
//   S = sum 1/2 (x f + f x) - (mu - mu_in) int (u n + n u) dA     membrane, interior viscosity
//   mu_in; S = sum 1/2 (x f + f x) - mu int (u n + n u) dA                solid or rigid (no fluid
//   inside;
//                                                                  zero for rigid motion anyway).
// With mu_in = mu and a force-free membrane S = 0, as a material surface of the fluid must give.
// The near-contact forces (paper 2.5) enter the sum too, at the nodes they are spread to: they
// stand for the traction the lattice does not resolve in a gap below a link (lubrication) or act
// between the bodies (contact), and either way the bulk stress holds their first moment: a body's
// share of the volume integral of sigma is the surface moment of the fluid's traction plus
// sum (x_i - c) F_i of the forces applied to it (Batchelor 1977). Without them a lubricated
// sliding gap would leave its stress out of mu_r.
#pragma once

#include <filesystem>
#include <vector>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "solid_fea/coupled/loads.hpp"
#include "solid_fea/coupled/scene.hpp"

namespace lbfea::solid {

/// One row of particles.csv.
struct ParticleRow {
  long step = 0;
  long particle = 0;
  Vec3 centre = Vec3::Zero(), velocity = Vec3::Zero(), omega = Vec3::Zero(), force = Vec3::Zero();
  double volume = 0, area = 0, D = 0, inclination_deg = 0, mean_radius = 0, radial_force = 0;
  Eigen::Matrix3d stresslet = Eigen::Matrix3d::Zero();
  double strain_energy = 0;
  /// The outline seen along the vorticity axis z (paper 3.6): major diameter and the width across.
  double profile_D1 = 0, profile_D2 = 0;
};

/// The viscosities the stresslet's velocity term needs (dynamic, lattice units).
struct Viscosities {
  double outside = 0.0;
  double inside = 0.0;  ///< a membrane's interior fluid
};

/// The coefficient of -int (u n + n u) dA in the stresslet of a body (see the header).
double stresslet_velocity_coefficient(const Body& b, const Viscosities& mu);

/// Least-squares angular velocity of nodes x with velocities v about centre c moving at V.
Vec3 fitted_spin(const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xd& v, const Vec3& c,
                 const Vec3& V);

class ParticleDiagnostics {
 public:
  ParticleDiagnostics(const CoupledScene& scene, Viscosities mu) : scene_(scene), mu_(mu) {}

  /// Appends one row per particle for `step`: the state of scene.system, the surfaces `xs` the
  /// fluid saw, this step's loads and the near-contact forces that acted with them (one per
  /// particle, spread to its nodes; empty without the model). Returns the rows added.
  std::span<const ParticleRow> record(long step, const std::vector<Eigen::Matrix3Xd>& xs,
                                      const Loads& loads,
                                      const std::vector<NodalForces>& contact = {});

  const std::vector<ParticleRow>& rows() const { return rows_; }
  /// Mean of f(row) over particle p's rows with step >= from (NaN when none).
  template <class F>
  double mean(long p, long from, F f) const {
    double s = 0;
    long n = 0;
    for (const ParticleRow& r : rows_)
      if (r.particle == p && r.step >= from) {
        s += f(r);
        ++n;
      }
    return n ? s / double(n) : std::nan("");
  }
  /// Period of particle p's mean-radius oscillation about `mean`, from its crossings (NaN: < 3).
  double oscillation_period(long p, double mean) const;
  /// Writes particles.csv (atomically).
  void write_csv(const std::filesystem::path& file) const;
  /// The rows so far into a checkpoint, and back (the summary's averages span a restart).
  void save(coupling::checkpoint::State& out) const;
  void restore(const coupling::checkpoint::Saved& in);

 private:
  ParticleRow diagnose(long step, long p, const Eigen::Matrix3Xd& x, const Loads& loads,
                       const NodalForces* contact) const;

  const CoupledScene& scene_;
  Viscosities mu_;
  std::vector<ParticleRow> rows_;
};

}  // namespace lbfea::solid
