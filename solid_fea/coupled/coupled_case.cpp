#include "solid_fea/coupled/coupled_case.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "coupling_protocol/units/dimensionless.hpp"
#include "solid_fea/coupled/contact_loads.hpp"
#include "solid_fea/coupled/scene.hpp"
#include "solid_fea/coupled/verification.hpp"

namespace lbfea::solid {

namespace proto = coupling::protocol;
using coupling::Case;
using coupling::CaseTable;

void add_coupled_keys(coupling::Schema& schema) {
  auto& s = schema.section("solid", "");
  s.string("spreading")
      .def("linear")
      .choices({"linear", "gaussian"})
      .help(
          "coupled: link forces to nodes, barycentric or the Gaussian of (2.15) (links traffic "
          "only)");
  s.real("sigma_f").def(1.0).greater_than(0.0).help(
      "coupled: sigma_F of the Gaussian spreading (2.15)");
  s.reals("gravity")
      .def(std::vector<double>{0.0, 0.0, 0.0})
      .length(3)
      .dimension(coupling::units::dim::Acceleration)
      .help(
          "coupled: acceleration on the particles; solid and rigid ones feel it less the displaced "
          "fluid "
          "(rho_f = 1): F = (m - V) g");
  s.real("capillary_number")
      .def(0.0)
      .at_least(0.0)
      .help(
          "coupled: Ca_G = mu gammadot a / G_s; sets each shell type's E (thickness kept) from the "
          "fluid's "
          "viscosity and wall shear rate; 0 = use E as given");
  s.integer("diagnostics_interval")
      .def(0)
      .at_least(0)
      .help("coupled: steps between rows of particles.csv; 0 = every 10 coupling steps");
  s.integer("average_steps")
      .def(0)
      .at_least(0)
      .help(
          "coupled: the summary's averages cover the last this many steps; 0 = the last fifth of "
          "the run");
  s.real("volume_tolerance")
      .def(0.2)
      .greater_than(0.0)
      .help(
          "coupled: largest relative change of a membrane's enclosed volume before the run stops "
          "as unstable");
  s.integer("growth_window")
      .def(250)
      .at_least(0)
      .help(
          "coupled: steps per window of the slow-growth check (rounded down to a multiple of "
          "the diagnostics interval, 4 rows at least); 0 = off");
  s.real("growth_factor")
      .def(1.5)
      .greater_than(1.0)
      .help(
          "coupled: a particle's deformation-energy oscillation growing by more than this from "
          "window to window, growth_windows times in a row, stops the run (exit 3)");
  s.integer("growth_windows")
      .def(3)
      .at_least(1)
      .help("coupled: consecutive growing windows that stop the run");
}

namespace {

void check_time_step(const CaseTable& s, long k) {
  if (analysis_of(s) != Analysis::Transient)
    s.fail("analysis", "must be \"transient\" in a coupled case (the fluid steps it in time)");
  // One source: the solid advances k lattice steps at a time.
  if (s.given("dt") && s.real("dt") != double(k))
    s.fail("dt", "is not used in a coupled case: the solid's step is coupling.solid_substeps = " +
                     std::to_string(k) +
                     " lattice steps; remove solid.dt (or set coupling.solid_substeps)");
}

void check_capillary_number(const Case& c, const proto::FlowScales& flow) {
  const CaseTable& s = c.table("solid");
  if (!(s.real("capillary_number") > 0.0)) return;
  if (flow.shear_rate == 0.0)
    s.fail("capillary_number",
           "needs a shear flow: make fluid.y_low and fluid.y_high moving walls "
           "with different x velocities");
  for (const auto& t : c.tables("solid.type"))
    if (kind_of(t) == TypeKind::Shell && shape_of(t) != Shape::Sphere)
      t.fail("shape",
             "must be a sphere when solid.capillary_number sets the modulus (Ca uses the radius)");
}

void check_oscillators(const Case& c, const proto::FlowScales& f) {
  for (const auto& t : c.tables("solid.type"))
    if (kind_of(t) == TypeKind::Oscillator &&
        (t.real("side") != double(f.ny) || t.real("side") != double(f.nz)))
      t.fail("side",
             "must equal fluid.ny and fluid.nz (" + std::to_string(f.ny) + ", " +
                 std::to_string(f.nz) +
                 "): an oscillator's plate spans the periodic cross-section of a column along x");
}

void check_spreading(const Case& c) {
  const CaseTable& s = c.table("solid");
  if (s.string("spreading") == "gaussian" &&
      proto::read_coupling(c).traffic == proto::Traffic::Nodal)
    s.fail("spreading",
           "needs coupling.traffic = \"links\": with nodal traffic the fluid spreads the link "
           "forces to the nodes itself, linearly; set coupling.traffic = \"links\" or "
           "solid.spreading = \"linear\"");
}

// A held offset keeps the images where the bodies were at t = 0, so only bodies that are not
// advected may sit between such faces; and a body held in place between sliding faces would meet
// images that slide past it, which is not the configuration it was held in.
void check_held_configuration(const Case& c, const proto::FlowScales& f) {
  if (!f.lees_edwards) return;
  for (const auto& t : c.tables("solid.type")) {
    const bool held = kind_of(t) == TypeKind::Rigid && t.boolean("held_in_place");
    if (f.lees_edwards_offset_held && !held)
      t.fail(kind_of(t) == TypeKind::Rigid ? "held_in_place" : "kind",
             "must hold the body in place (kind = \"rigid\", held_in_place = true) when "
             "fluid.lees_edwards_offset = \"held\": the images do not follow a body that moves; "
             "set fluid.lees_edwards_offset = \"sliding\" for advected bodies");
    if (!f.lees_edwards_offset_held && held)
      t.fail("held_in_place",
             "needs fluid.lees_edwards_offset = \"held\" between Lees-Edwards faces: with a "
             "sliding offset the images move past a body held in place");
  }
}

}  // namespace

void check_coupled_case(const Case& c) {
  const proto::FlowScales flow = proto::flow_scales(c);
  check_time_step(c.table("solid"), long(proto::read_coupling(c).substeps));
  check_capillary_number(c, flow);
  check_oscillators(c, flow);
  check_spreading(c);
  check_held_configuration(c, flow);
  check_placement(c, flow.whole_box());
  check_contact_case(c, flow);
  if (const CoupledStudy* study = coupled_study(c)) study->check(c);
}

std::vector<std::string> dimensionless_report(const Case& c) {
  namespace u = coupling::units;
  if (!c.file_has_top_level("fluid") || c.has("coupling.synthetic")) return {};
  const proto::FlowScales flow = proto::flow_scales(c);
  const u::Scales& sc = c.scales();
  const CaseTable& solid = c.table("solid");
  const double Ca_set = solid.real("capillary_number");
  std::vector<std::string> lines;
  if (flow.shear_rate == 0.0) {
    lines.push_back(
        "dimensionless groups: no shear rate (Ca_G and Re_p need moving y walls or Lees-Edwards "
        "faces)");
    return lines;
  }
  auto fmt = [](const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return std::string(buf);
  };
  for (const auto& t : c.tables("solid.type")) {
    const Shape shape = shape_of(t);
    double a = 0.0;
    const char* which = "";
    if (shape == Shape::Sphere) a = t.real("radius"), which = "radius";
    if (shape == Shape::Rbc) a = 0.5 * t.real("diameter"), which = "major radius D/2";
    if (shape == Shape::Ellipsoid) {
      const auto& ax = t.reals("semi_axes");
      a = *std::max_element(ax.begin(), ax.end()), which = "largest semi-axis";
    }
    if (!(a > 0.0)) continue;  // a Gmsh shape or a plate: no radius from the case
    const double re =
        u::particle_reynolds_number(flow.density, std::abs(flow.shear_rate), a, flow.viscosity);
    std::string line = "type " + t.string("name") + ": a = " + fmt("%.6g", a) + " (" + which + ")";
    if (sc.physical) line += " = " + fmt("%.4g", sc.to_si(a, u::dim::Length) * 1e6) + " um";
    line += ", Re_p = rho gammadot a^2 / mu = " + fmt("%.4g", re);
    if (kind_of(t) == TypeKind::Shell) {
      // G_S: the membrane modulus, else the shell's E t / (2 (1 + nu)).
      const double G = t.real("membrane_shear_modulus") > 0.0
                           ? t.real("membrane_shear_modulus")
                           : t.real("E") * t.real("thickness") / (2.0 * (1.0 + t.real("nu")));
      const double ca = Ca_set > 0.0
                            ? Ca_set
                            : u::capillary_number(flow.viscosity, std::abs(flow.shear_rate), a, G);
      line += ", G_S = " + fmt("%.6g", G);
      if (sc.physical) line += " = " + fmt("%.4g", sc.to_si(G, u::dim::Tension) * 1e3) + " dyn/cm";
      line += ", Ca_G = mu gammadot a / G_S = " + fmt("%.4g", ca);
      if (Ca_set > 0.0) line += " (set by solid.capillary_number)";
    }
    lines.push_back(line);
  }
  return lines;
}

}  // namespace lbfea::solid
