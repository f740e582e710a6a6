#include "coupling_protocol/interface/flow_scales.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <toml.hpp>

#include "coupling_protocol/units/lattice_units.hpp"

namespace lbfea::coupling::protocol {

namespace {

/// The value of a foreign key as TOML, or nullopt when absent.
std::optional<toml::value> value_of(const Case& c, const std::string& key) {
  auto text = c.lattice_value("fluid." + key);
  if (!text) return std::nullopt;
  try {
    std::istringstream in("v = " + *text);
    return toml::find(toml::parse(in, "fluid." + key), "v");
  } catch (const std::exception&) {
    // A bare word given with --set (fluid.y_low=moving_wall) is a string.
    return toml::value(*text);
  }
}

double number(const toml::value& v, const std::string& key) {
  if (v.is_integer()) return double(v.as_integer());
  if (v.is_floating()) return v.as_floating();
  throw InputError("fluid." + key + " must be a number");
}

}  // namespace

FlowScales flow_scales(const Case& c) {
  if (!c.file_has_top_level("fluid"))
    throw InputError(c.path().string() +
                     ": the solid needs the fluid's scales but the case has no [fluid]");
  FlowScales s;
  namespace fd = units::fluid_defaults;
  auto real = [&](const char* key, double fallback) {
    const auto v = value_of(c, key);
    return v ? number(*v, key) : fallback;
  };
  const double tau = real("tau", fd::tau);
  s.viscosity = units::dynamic_viscosity(tau);
  const double rho_in = real("interior_density", fd::interior_density);
  const double tau_in = units::interior_relaxation_time(
      real("interior_tau", fd::interior_tau), real("interior_viscosity", fd::interior_viscosity),
      tau, rho_in);
  s.interior_viscosity = units::dynamic_viscosity(tau_in, rho_in);
  for (auto [key, n] : {std::pair{"nx", &s.nx}, std::pair{"ny", &s.ny}, std::pair{"nz", &s.nz}}) {
    const auto v = value_of(c, key);
    *n = v ? long(number(*v, key)) : 0;
  }
  auto face = [&](const char* key) {
    auto v = value_of(c, key);
    return v && v->is_string() ? v->as_string().str : std::string(units::fluid_defaults::face);
  };
  auto ux = [&](const char* key) {
    auto v = value_of(c, key);
    if (!v || !v->is_array() || v->as_array().empty()) return 0.0;
    return number(v->as_array()[0], key);
  };
  for (int a = 0; a < 3; ++a)
    s.periodic[a] = face((std::string(1, char('x' + a)) + "_low").c_str()) ==
                    std::string(units::fluid_defaults::face);
  static const char* faces[6] = {"x_low", "x_high", "y_low", "y_high", "z_low", "z_high"};
  for (int k = 0; k < 6; ++k) {
    if (face(faces[k]) != "moving_wall") continue;
    const auto v = value_of(c, std::string(faces[k]) + "_velocity");
    if (!v || !v->is_array()) continue;
    for (std::size_t a = 0; a < 3 && a < v->as_array().size(); ++a)
      s.wall_velocity[std::size_t(k)][a] =
          number(v->as_array()[a], std::string(faces[k]) + "_velocity");
  }
  if (face("y_low") == "moving_wall" && face("y_high") == "moving_wall" && s.ny > 0)
    s.shear_rate = (ux("y_high_velocity") - ux("y_low_velocity")) / double(s.ny);
  {
    const auto v = value_of(c, "initial");
    if (v && v->is_string()) s.initial = v->as_string().str;
    if (const auto u = value_of(c, "initial_velocity"); u && u->is_array())
      for (std::size_t a = 0; a < 3 && a < u->as_array().size(); ++a)
        s.initial_velocity[a] = number(u->as_array()[a], "initial_velocity");
    if (const auto g = value_of(c, "body_force"); g && g->is_array() && !g->as_array().empty())
      s.body_force_x = number(g->as_array()[0], "body_force");
  }
  if (face("y_low") == "lees_edwards") {
    s.lees_edwards = true;
    const auto v = value_of(c, "shear_rate");
    s.shear_rate = v ? number(*v, "shear_rate") : 0.0;
    s.lees_edwards_offset_held = face("lees_edwards_offset") == std::string("held");
  }
  return s;
}

BoundarySpeed max_boundary_speed(const FlowScales& f) {
  BoundarySpeed b;
  auto offer = [&](double u, std::string key) {
    if (u > b.speed) b = {u, std::move(key)};
  };
  static const char* faces[6] = {"x_low", "x_high", "y_low", "y_high", "z_low", "z_high"};
  for (std::size_t k = 0; k < 6; ++k) {
    const auto& w = f.wall_velocity[k];
    offer(std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), std::string(faces[k]) + "_velocity");
  }
  if (f.lees_edwards) offer(std::abs(f.shear_rate) * double(f.ny) * 0.5, "shear_rate");
  if (f.initial == "uniform") {
    const auto& v = f.initial_velocity;
    offer(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), "initial_velocity");
  }
  return b;
}

bool undisturbed_motion(const FlowScales& f, const std::array<double, 3>& x,
                        std::array<double, 3>& velocity, std::array<double, 3>& spin) {
  velocity = {0.0, 0.0, 0.0};
  spin = {0.0, 0.0, 0.0};
  const double H = double(f.ny), y = x[1];
  double u = 0.0, dudy = 0.0;  // u_x(y) of the profiles below and its slope
  if (f.initial == "rest") return true;
  if (f.initial == "uniform") {
    velocity = f.initial_velocity;
    return true;
  }
  if (f.initial == "couette") {  // the moving y walls' velocities (fluid_lbm/analytic)
    const double ul = f.wall_velocity[2][0], uh = f.wall_velocity[3][0];
    u = ul + (uh - ul) * y / H;
    dudy = (uh - ul) / H;
  } else if (f.initial == "shear") {  // Lees-Edwards: zero at the mid-plane
    u = f.shear_rate * (y - 0.5 * H);
    dudy = f.shear_rate;
  } else if (f.initial == "poiseuille") {
    const double nu = f.viscosity / f.density;
    u = f.body_force_x * y * (H - y) / (2.0 * nu);
    dudy = f.body_force_x * (H - 2.0 * y) / (2.0 * nu);
  } else {
    return false;
  }
  velocity[0] = u;
  spin[2] = -0.5 * dudy;  // omega_z = -du_x/dy; a free sphere turns at half of it
  return true;
}

double lees_edwards_offset(double velocity, long t, long nx) {
  const double d = std::fmod(velocity * double(t), double(nx));
  return d < 0.0 ? d + double(nx) : d;
}

}  // namespace lbfea::coupling::protocol
