#include "coupling_protocol/units/dimensionless.hpp"

#include <cmath>
#include <cstdio>

#include "coupling_protocol/interface/flow_scales.hpp"
#include "coupling_protocol/units/lattice_units.hpp"

namespace lbfea::coupling::units {

namespace {

bool has_flow(const Case& c) {
  return c.file_has_top_level("fluid") && !c.has("coupling.synthetic");
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

double mach_number(double speed) {
  return speed / std::sqrt(kSoundSpeedSquared);
}

double case_mach_number(const Case& c) {
  if (!has_flow(c)) return 0.0;
  return mach_number(protocol::max_boundary_speed(protocol::flow_scales(c)).speed);
}

void check_mach(const Case& c) {
  if (!c.scales().physical || !has_flow(c)) return;
  const auto b = protocol::max_boundary_speed(protocol::flow_scales(c));
  const double ma = mach_number(b.speed), limit = c.table("units").real("max_mach");
  if (!(ma > limit)) return;
  const Scales& s = c.scales();
  const std::string why =
      "gives a boundary speed of " + fmt("%.4g", b.speed) + " lattice units (" +
      fmt("%.4g", s.to_si(b.speed, dim::Velocity)) +
      " m/s) and a Mach number U / c_s = " + fmt("%.3g", ma) +
      ", above units.max_mach = " + fmt("%.3g", limit) +
      " (the lattice's compressibility error grows as Ma^2); lower it with a finer lattice "
      "(smaller units.dx), a smaller fluid.tau (a shorter dt), or a slower boundary";
  if (c.has("fluid")) c.table("fluid").fail(b.key, why);  // the fluid owns [fluid]: its lines
  const auto text = c.lattice_value("fluid." + b.key);
  throw InputError(c.path().string() + ": fluid." + b.key + " = " + text.value_or("?") + " " + why);
}

std::vector<std::string> flow_report(const Case& c) {
  if (!has_flow(c)) return {};
  const protocol::FlowScales f = protocol::flow_scales(c);
  const auto b = protocol::max_boundary_speed(f);
  const Scales& s = c.scales();
  std::vector<std::string> lines;
  std::string l = "flow: Mach = max boundary speed / c_s = " + fmt("%.4g", mach_number(b.speed));
  if (!b.key.empty()) l += " (fluid." + b.key + ": U = " + fmt("%.4g", b.speed) + " lattice";
  if (!b.key.empty() && s.physical)
    l += " = " + fmt("%.4g", s.to_si(b.speed, dim::Velocity)) + " m/s";
  if (!b.key.empty()) l += ")";
  lines.push_back(l);
  if (f.shear_rate != 0.0) {
    std::string g = "flow: shear rate gammadot = " + fmt("%.6g", f.shear_rate) + " lattice";
    if (s.physical) g += " = " + fmt("%.6g", s.to_si(f.shear_rate, dim::Rate)) + " 1/s";
    lines.push_back(g + "; Ca_G and Re_p per particle type: the [solid] section");
  }
  return lines;
}

}  // namespace lbfea::coupling::units
