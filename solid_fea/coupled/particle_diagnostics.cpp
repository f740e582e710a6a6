#include "solid_fea/coupled/particle_diagnostics.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include <Eigen/Dense>

#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/run/run.hpp"
#include "solid_fea/particle/surface_diagnostics.hpp"

namespace lbfea::solid {

namespace proto = coupling::protocol;

double stresslet_velocity_coefficient(const Body& b, const Viscosities& mu) {
  return b.membrane ? mu.outside - mu.inside : mu.outside;
}

Vec3 fitted_spin(const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xd& v, const Vec3& c,
                 const Vec3& V) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Vec3 rhs = Vec3::Zero();
  for (long i = 0; i < x.cols(); ++i) {
    const Vec3 d = x.col(i) - c, u = v.col(i) - V;
    A += d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose();
    rhs += d.cross(u);
  }
  return A.ldlt().solve(rhs);
}

namespace {

/// The points and forces of the stresslet's sum: the link crossings on the surface (links
/// traffic) or, with nodal traffic, the nodes and their spread forces.
void stresslet_points(const Body& b, const Eigen::Matrix3Xd& x, const NodalForces& f,
                      const Loads& loads, long p, std::vector<double>& pts,
                      std::vector<double>& fs) {
  if (loads.traffic() == proto::Traffic::Links) {
    for (const proto::Link& l : loads.links(p)) {
      const std::int32_t* t = &b.triangles[3 * std::size_t(l.triangle)];
      const double w[3] = {1.0 - l.bary[0] - l.bary[1], l.bary[0], l.bary[1]};
      for (int a = 0; a < 3; ++a) {
        double xa = 0;
        for (int q = 0; q < 3; ++q) xa += w[q] * x(a, t[q]);
        pts.push_back(xa);
        fs.push_back(l.force[a]);
      }
    }
  } else {
    pts.assign(x.data(), x.data() + x.size());
    fs.assign(f.force.data(), f.force.data() + f.force.size());
  }
}

}  // namespace

ParticleRow ParticleDiagnostics::diagnose(long step, long p, const Eigen::Matrix3Xd& x,
                                          const Loads& loads, const NodalForces* contact) const {
  const ParticleSystem& sys = scene_.system;
  const Body& b = scene_.bodies[std::size_t(p)];
  const NodalForces& f = loads.forces()[std::size_t(p)];
  ParticleRow r;
  r.step = step;
  r.particle = p;
  r.velocity = sys.linear_momentum(p) / scene_.mass(p);
  r.force = f.force.rowwise().sum();
  r.strain_energy = sys.strain_energy(p);
  if (!b.closed) {  // an oscillator's plate: where it is, how fast, what load
    r.centre = sys.pose(p).centre;
    return r;
  }
  const Eigen::Matrix3Xd v = sys.velocities(p);
  std::span<const double> xspan(x.data(), std::size_t(x.size()));
  const SurfaceMeasures m = measure_surface(xspan, b.triangles);
  r.centre = m.centroid;
  r.volume = m.volume;
  r.area = m.area;
  const TaylorDeformation td = taylor_deformation(m, 0, 1);
  r.D = td.D;
  r.inclination_deg = td.inclination_rad * 180.0 / M_PI;
  r.mean_radius = mean_radius(x, m.centroid);
  const SideProfile side = side_profile(xspan, 2);
  r.profile_D1 = side.D1;
  r.profile_D2 = side.D2;
  for (long i = 0; i < x.cols(); ++i) {
    const Vec3 d = x.col(i) - m.centroid;
    if (d.norm() > 0) r.radial_force += f.force.col(i).dot(d) / d.norm();
  }
  r.omega = fitted_spin(x, v, m.centroid, r.velocity);
  std::vector<double> pts, fs;
  stresslet_points(b, x, f, loads, p, pts, fs);
  if (contact)
    for (long i = 0; i < std::min(x.cols(), contact->force.cols()); ++i) {
      if (contact->force.col(i).isZero(0.0)) continue;
      for (int a = 0; a < 3; ++a) {
        pts.push_back(x(a, i));
        fs.push_back(contact->force(a, i));
      }
    }
  std::vector<double> vel(v.data(), v.data() + v.size());
  r.stresslet = stresslet(pts, fs, m.centroid, xspan, b.triangles, vel,
                          stresslet_velocity_coefficient(b, mu_));
  return r;
}

std::span<const ParticleRow> ParticleDiagnostics::record(long step,
                                                         const std::vector<Eigen::Matrix3Xd>& xs,
                                                         const Loads& loads,
                                                         const std::vector<NodalForces>& contact) {
  const std::size_t first = rows_.size();
  for (long p = 0; p < scene_.size(); ++p)
    rows_.push_back(diagnose(step, p, xs[std::size_t(p)], loads,
                             std::size_t(p) < contact.size() ? &contact[std::size_t(p)] : nullptr));
  return std::span<const ParticleRow>(rows_).subspan(first);
}

double ParticleDiagnostics::oscillation_period(long p, double mean) const {
  std::vector<double> crossings;
  const ParticleRow* prev = nullptr;
  for (const ParticleRow& r : rows_) {
    if (r.particle != p) continue;
    if (prev) {
      const double a = prev->mean_radius - mean, b = r.mean_radius - mean;
      if ((a < 0) != (b < 0) && a != b)
        crossings.push_back(double(prev->step) + (double(r.step - prev->step)) * a / (a - b));
    }
    prev = &r;
  }
  if (crossings.size() < 3) return std::nan("");
  return 2.0 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
}

void ParticleDiagnostics::write_csv(const std::filesystem::path& file) const {
  std::string text =
      "step,particle,cx,cy,cz,vx,vy,vz,wx,wy,wz,fx,fy,fz,volume,area,taylor_D,inclination_deg,mean_"
      "radius,"
      "radial_force,S11,S12,S13,S22,S23,S33,strain_energy,profile_D1,profile_D2\n";
  char buf[1024];
  for (const ParticleRow& r : rows_) {
    std::snprintf(buf, sizeof buf,
                  "%ld,%ld,%.10g,%.10g,%.10g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.10g,%."
                  "10g,%.8g,%.6f,%.10g,"
                  "%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.10g,%.10g\n",
                  r.step, r.particle, r.centre.x(), r.centre.y(), r.centre.z(), r.velocity.x(),
                  r.velocity.y(), r.velocity.z(), r.omega.x(), r.omega.y(), r.omega.z(),
                  r.force.x(), r.force.y(), r.force.z(), r.volume, r.area, r.D, r.inclination_deg,
                  r.mean_radius, r.radial_force, r.stresslet(0, 0), r.stresslet(0, 1),
                  r.stresslet(0, 2), r.stresslet(1, 1), r.stresslet(1, 2), r.stresslet(2, 2),
                  r.strain_energy, r.profile_D1, r.profile_D2);
    text += buf;
  }
  coupling::write_file_atomically(file, text);
}

}  // namespace lbfea::solid

namespace lbfea::solid {

namespace {
// step, particle, 4 vectors, 6 scalars, S, energy, the side profile's two diameters
constexpr std::size_t kRowDoubles = 32;
}  // namespace

void ParticleDiagnostics::save(coupling::checkpoint::State& out) const {
  std::vector<double> v;
  v.reserve(kRowDoubles * rows_.size());
  for (const ParticleRow& r : rows_) {
    v.push_back(double(r.step));
    v.push_back(double(r.particle));
    for (const Vec3* x : {&r.centre, &r.velocity, &r.omega, &r.force})
      v.insert(v.end(), x->data(), x->data() + 3);
    v.insert(v.end(), {r.volume, r.area, r.D, r.inclination_deg, r.mean_radius, r.radial_force});
    v.insert(v.end(), r.stresslet.data(), r.stresslet.data() + 9);
    v.insert(v.end(), {r.strain_energy, r.profile_D1, r.profile_D2});
  }
  out.array("solid.diagnostics.rows", v);
  // The row's width, so that a checkpoint of another row layout is refused, not misread.
  out.value("solid.diagnostics.row_width", std::int64_t(kRowDoubles));
}

void ParticleDiagnostics::restore(const coupling::checkpoint::Saved& in) {
  // A checkpoint without the width (rows of 30 values, before the side profile) is refused by
  // Saved itself: the missing section, named.
  const auto width = in.value<std::int64_t>("solid.diagnostics.row_width");
  const std::vector<double> v = in.array<double>("solid.diagnostics.rows");
  if (width != std::int64_t(kRowDoubles) || v.size() % kRowDoubles != 0)
    throw coupling::InputError(
        in.file().string() + ": solid.diagnostics.rows has rows of " + std::to_string(width) +
        " values (" + std::to_string(v.size()) + " in all), this lbfea-solid writes " +
        std::to_string(kRowDoubles) +
        ": a checkpoint of another version; restart from one of this version or run from the "
        "start");
  rows_.assign(v.size() / kRowDoubles, ParticleRow{});
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const double* d = v.data() + kRowDoubles * i;
    ParticleRow& r = rows_[i];
    r.step = long(d[0]);
    r.particle = long(d[1]);
    for (Vec3* x : {&r.centre, &r.velocity, &r.omega, &r.force}) {
      *x = Vec3(d[2], d[3], d[4]);
      d += 3;
    }
    r.volume = d[2];
    r.area = d[3];
    r.D = d[4];
    r.inclination_deg = d[5];
    r.mean_radius = d[6];
    r.radial_force = d[7];
    std::copy(d + 8, d + 17, r.stresslet.data());
    r.strain_energy = d[17];
    r.profile_D1 = d[18];
    r.profile_D2 = d[19];
  }
}

}  // namespace lbfea::solid
