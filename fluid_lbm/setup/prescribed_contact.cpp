#include "fluid_lbm/setup/prescribed_contact.hpp"

#include <chrono>
#include <cmath>

#include "coupling_protocol/units/lattice_units.hpp"
#include "fluid_lbm/coupled/contact_guard.hpp"

namespace lbfea::fluid {
namespace {

double largest_speed(const std::vector<PrescribedParticle>& moving) {
  double u = 0.0;
  for (const auto& m : moving) {
    const auto& v = m.velocity();
    u = std::max(u, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  return u;
}

std::vector<std::span<const std::int32_t>> topologies(const std::vector<PrescribedParticle>& m) {
  std::vector<std::span<const std::int32_t>> t;
  for (const auto& p : m) t.emplace_back(p.reference().triangles);
  return t;
}

/// Wall velocities per face (2 axis + side): the moving walls' prescribed velocity.
std::array<coupling::contact::Vec, 6> wall_velocities(const FluidParams& f) {
  std::array<coupling::contact::Vec, 6> v{};
  for (std::size_t face = 0; face < 6; ++face)
    if (f.faces.face[face].kind == FaceKind::MovingWall) v[face] = f.faces.face[face].velocity;
  return v;
}

}  // namespace

PrescribedContact::PrescribedContact(const coupling::Case& c, const FluidParams& fluid,
                                     const std::vector<ParticleSetup>& parts,
                                     const std::vector<PrescribedParticle>& moving)
    : moving_(moving),
      model_(coupling::contact::read_contact(c),
             coupling::contact::Box::from_region(whole_box(fluid), wall_velocities(fluid)),
             coupling::units::dynamic_viscosity(fluid.tau), largest_speed(moving),
             topologies(moving_)),
      force_(moving.size(), {0.0, 0.0, 0.0}) {
  for (const auto& p : parts) radius_.push_back(p.radius);
}

void PrescribedContact::evaluate(double t, long step) {
  if (!enabled()) return;
  const auto start = std::chrono::steady_clock::now();
  std::vector<coupling::contact::Surface> bodies;
  for (std::size_t p = 0; p < moving_.size(); ++p) {
    const SurfaceState s = moving_[p].at(t);
    bodies.push_back({s.xyz, s.velocity, s.triangles, radius_[p]});
  }
  model_.evaluate(bodies, step);
  for (std::size_t p = 0; p < moving_.size(); ++p) force_[p] = model_.total_force(p);
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++evaluations_;
  const auto& s = model_.summary();
  links_max_ = std::max(links_max_, s.links);
  contact_links_max_ = std::max(contact_links_max_, s.contact_links);
  min_gap_ = std::min(min_gap_, s.min_gap);
}

nlohmann::json PrescribedContact::report() const {
  const auto& s = model_.settings();
  nlohmann::json j = {{"enabled", s.enabled}};
  if (!s.enabled) return j;
  j["q_bar"] = s.q_bar;
  j["cutoff_over_radius"] = s.cutoff_over_radius;
  j["length_over_radius"] = s.length_over_radius;
  j["velocity_scale"] = s.velocity_scale > 0.0 ? s.velocity_scale : largest_speed(moving_);
  j["links_max"] = links_max_;
  j["contact_links_max"] = contact_links_max_;
  j["min_link_gap"] = min_gap_ < 1e300 ? nlohmann::json(min_gap_) : nlohmann::json(nullptr);
  j["evaluations"] = evaluations_;
  j["seconds_per_evaluation"] = evaluations_ > 0 ? seconds_ / double(evaluations_) : 0.0;
  j["time_of_t_plus_1"] =
      "prescribed motion: evaluated on the surfaces at t + 1, no iteration needed (2.19)";
  return j;
}

}  // namespace lbfea::fluid
