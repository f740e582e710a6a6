#include "fluid_lbm/setup/fluid_case.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/endpoint/participant.hpp"
#include "fluid_lbm/analytic/analytic.hpp"
#include "fluid_lbm/setup/particle_case.hpp"

namespace lbfea::fluid {
namespace {

const char* kFaceKeys[6] = {"x_low", "x_high", "y_low", "y_high", "z_low", "z_high"};

FaceKind face_kind(const std::string& s) {
  if (s == "wall") return FaceKind::Wall;
  if (s == "moving_wall") return FaceKind::MovingWall;
  if (s == "lees_edwards") return FaceKind::LeesEdwards;
  return FaceKind::Periodic;
}

}  // namespace

coupling::Schema fluid_schema() {
  auto schema = coupling::Schema::with_common_sections();
  auto& f = schema.section("fluid", "the D3Q19 lattice-Boltzmann fluid (lattice units)");
  for (const char* n : {"nx", "ny", "nz"})
    f.integer(n)
        .required()
        .at_least(1, "a box needs at least one node per axis")
        .help("box size in nodes");
  f.string("collision").def("bgk").choices({"bgk", "trt"}).help("collision operator (paper: bgk)");
  f.real("tau")
      .def(coupling::units::fluid_defaults::tau)
      .greater_than(0.5, "the viscosity (tau - 1/2)/3 would not be positive")
      .help("relaxation time; nu = (tau - 1/2)/3");
  f.real("trt_lambda")
      .def(3.0 / 16.0)
      .greater_than(0.0, "the odd relaxation time would be <= 1/2")
      .help("TRT magic parameter (tau+ - 1/2)(tau- - 1/2); 3/16 puts walls exactly halfway");
  f.string("precision")
      .def("double")
      .choices({"double", "float"})
      .help("population storage; float stores f - w");
  f.reals("body_force")
      .def(std::vector<double>{0.0, 0.0, 0.0})
      .length(3)
      .dimension(coupling::units::dim::ForceDensity)
      .help("uniform body force per unit volume (Guo forcing)");
  for (const char* n : kFaceKeys) {
    f.string(n)
        .def(coupling::units::fluid_defaults::face)
        .choices({"periodic", "wall", "moving_wall", "lees_edwards"})
        .help("boundary on this face of the box (lees_edwards: y faces only, both of them)");
    f.reals(std::string(n) + "_velocity")
        .def(std::vector<double>{0.0, 0.0, 0.0})
        .length(3)
        .dimension(coupling::units::dim::Velocity)
        .help("velocity of a moving_wall face (tangential)");
  }
  f.real("shear_rate")
      .def(0.0)
      .dimension(coupling::units::dim::Rate)
      .help(
          "lees_edwards faces: the imposed shear rate gammadot (lattice units); the image above "
          "moves at gammadot ny along x");
  f.string("lees_edwards_interpolation")
      .def("cubic")
      .choices({"cubic", "linear"})
      .help(
          "lees_edwards faces: interpolation of the populations at the non-integer offset (cubic "
          "keeps second order; linear never overshoots but is first order)");
  f.string("lees_edwards_offset")
      .def("sliding")
      .choices({"sliding", "held"})
      .help(
          "lees_edwards faces: sliding, the images' x offset grows as gammadot ny t (paper 2.6); "
          "held, it stays 0 while the faces keep the velocity jump gammadot ny: the "
          "instantaneous flow of a configuration that is not advected (Fig. 11's cubic array, "
          "with solid.type.held_in_place)");
  f.string("initial")
      .def("rest")
      .choices({"rest", "uniform", "taylor_green", "poiseuille", "couette", "shear"})
      .help(
          "initial state: at rest, uniform initial_velocity, or an analytic solution (shear: "
          "u_x = shear_rate (y - ny/2))");
  f.reals("initial_velocity")
      .def(std::vector<double>{0.0, 0.0, 0.0})
      .length(3)
      .dimension(coupling::units::dim::Velocity)
      .help("velocity of the uniform initial state");
  f.real("tg_u0")
      .def(0.01)
      .greater_than(0.0)
      .less_than(0.3, "the Mach number would be too high")
      .dimension(coupling::units::dim::Velocity)
      .help("Taylor-Green velocity amplitude");
  f.string("analytic")
      .def("none")
      .choices({"none", "poiseuille", "couette", "taylor_green", "periodic_sphere_drag",
                "membrane_pressure", "approaching_spheres", "sphere_wall_approach", "uniform_shear",
                "shear_startup"})
      .help("analytic solution to report relative_error against in summary.json");
  f.integer("check_interval")
      .def(100)
      .at_least(1)
      .help("steps between mass/momentum/Mach/NaN checks");
  f.real("mach_limit")
      .def(0.5)
      .greater_than(0.0)
      .help("largest |u|/c_s before the run stops as unstable");
  f.real("mass_tolerance")
      .def(1e-6)
      .greater_than(0.0)
      .help("largest relative change of total mass before the run stops as unstable");
  f.integer("threads").def(0).at_least(0).help("OpenMP threads; 0 = OpenMP's default");
  f.integer("force_average_steps")
      .def(0)
      .at_least(0)
      .help(
          "particles: steps the reported mean force is averaged over; 0 = the last tenth of the "
          "run");
  f.real("interior_tau")
      .def(coupling::units::fluid_defaults::interior_tau)
      .at_least(0.0)
      .help(
          "coupled membranes (capsules, cells): relaxation time inside; 0 = tau (e.g. 6 cP "
          "haemoglobin in 1.2 cP plasma)");
  f.real("interior_viscosity")
      .def(coupling::units::fluid_defaults::interior_viscosity)
      .at_least(0.0)
      .dimension(coupling::units::dim::Viscosity)
      .help(
          "coupled membranes: dynamic viscosity inside instead of interior_tau, e.g. \"6 cP\" "
          "with physical [units]; tau_in = 1/2 + 3 mu_in / interior_density; 0 = not given");
  f.real("interior_density")
      .def(coupling::units::fluid_defaults::interior_density)
      .greater_than(0.0)
      .help(
          "coupled membranes: initial density inside (paper 3.1 inflates with it: P = c_s^2 "
          "(rho_in - 1))");
  add_particle_schema(schema);
  coupling::contact::add_contact_section(schema);
  schema.foreign("solid").foreign("coupling").foreign("particles");
  return schema;
}

void check_fluid_memory(const coupling::CaseTable& f, double machine_bytes) {
  const double nodes = double(f.integer("nx")) * double(f.integer("ny")) * double(f.integer("nz"));
  const double per_node =
      fluid_bytes_per_node(f.string("precision") == "float" ? Precision::Float : Precision::Double);
  const double need = nodes * per_node;
  if (machine_bytes > 0.0 && need > 0.8 * machine_bytes) {
    char buf[400];
    std::snprintf(
        buf, sizeof buf,
        "gives a box of %.3g nodes that needs about %.3g GiB (%.0f bytes per node: populations and "
        "output buffers), more than 80 %% of this machine's %.3g GiB; shrink the box%s",
        nodes, need / 1073741824.0, per_node, machine_bytes / 1073741824.0,
        f.string("precision") == "float" ? "" : " or set fluid.precision = \"float\"");
    f.fail("nx", buf);
  }
}

double fluid_bytes_per_node(Precision precision) {
  // 19 populations (one array, AA pattern), the output's rho and u (4 doubles), a particle mask
  // byte and a node flag byte; halos and link lists are small against these.
  const double population = precision == Precision::Float ? sizeof(float) : sizeof(double);
  return 19.0 * population + 4.0 * sizeof(double) + 2.0;
}

double machine_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
}

namespace {

/// Lees-Edwards faces: the y pair, x and z periodic, a shear rate, no particles yet.
void check_lees_edwards(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  for (const char* side : {"x_low", "x_high", "z_low", "z_high"})
    if (f.string(side) == "lees_edwards")
      f.fail(side,
             "can not be lees_edwards: the shear faces are the y faces (flow along x, shear along "
             "y, as in the paper); set y_low and y_high = \"lees_edwards\"");
  const bool lo = f.string("y_low") == "lees_edwards", hi = f.string("y_high") == "lees_edwards";
  const bool sheared = lo || hi;
  const std::string an = f.string("analytic"), in = f.string("initial");
  if (!sheared) {
    if (f.string("lees_edwards_interpolation") != "cubic")
      f.fail("lees_edwards_interpolation", "is only used by lees_edwards faces; remove the key");
    if (f.string("lees_edwards_offset") != "sliding")
      f.fail("lees_edwards_offset", "is only used by lees_edwards faces; remove the key");
    if (f.real("shear_rate") != 0.0)
      f.fail("shear_rate",
             "is only used by lees_edwards faces; set y_low and y_high = "
             "\"lees_edwards\" or remove the key");
    for (const auto& [key, value] : {std::pair{"analytic", an}, std::pair{"initial", in}})
      if (value == "uniform_shear" || value == "shear_startup" || value == "shear")
        f.fail(key, "= \"" + value + "\" needs lees_edwards faces on y_low and y_high");
    return;
  }
  if (lo != hi)
    f.fail(lo ? "y_high" : "y_low", "must be lees_edwards too: the shear faces come as a pair");
  if (f.string("x_low") != "periodic" || f.string("z_low") != "periodic")
    f.fail(f.string("x_low") != "periodic" ? "x_low" : "z_low",
           "must be periodic with lees_edwards y faces (the images shift along x)");
  const double gammadot = f.real("shear_rate");
  if (gammadot == 0.0)
    f.fail("shear_rate", "must be set (non-zero) for lees_edwards faces, e.g. shear_rate = 1e-4");
  // The fastest fluid is at the faces, U / 2 from the box's mean.
  if (std::abs(gammadot) * double(f.integer("ny")) * 0.5 * std::sqrt(3.0) >= f.real("mach_limit"))
    f.fail("shear_rate", "gives face velocities +-shear_rate ny / 2 above fluid.mach_limit");
  if (!c.tables("fluid.particle").empty())
    f.fail("y_low",
           "= \"lees_edwards\" with prescribed particles ([[fluid.particle]]) is not implemented "
           "yet (a coupled run, lbfea run, moves its particles across the faces)");
  if ((an == "uniform_shear" || an == "shear_startup") &&
      f.reals("body_force") != std::vector<double>{0.0, 0.0, 0.0})
    f.fail("body_force", "must be zero for the analytic shear solutions");
  if (an == "uniform_shear" && in != "shear")
    f.fail("analytic", "= \"uniform_shear\" needs initial = \"shear\" (the steady state)");
  if (an == "shear_startup" && in != "rest")
    f.fail("analytic", "= \"shear_startup\" needs initial = \"rest\" (start-up from rest)");
}

}  // namespace

void check_fluid_case(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  if (f.real("interior_tau") > 0.0 && f.real("interior_viscosity") > 0.0)
    f.fail("interior_viscosity",
           "and fluid.interior_tau both set the viscosity inside membranes; give one of them");
  check_fluid_memory(f, machine_memory_bytes());
  check_lees_edwards(c);
  check_particle_case(c);
  for (int a = 0; a < 3; ++a) {
    const std::string lo = kFaceKeys[2 * a], hi = kFaceKeys[2 * a + 1];
    if ((f.string(lo) == "periodic") != (f.string(hi) == "periodic"))
      f.fail(lo, "but " + c.table("fluid").section() + "." + hi + " = \"" + f.string(hi) +
                     "\": a periodic axis must be periodic on both faces; make both periodic or "
                     "neither");
    for (const auto& side : {lo, hi}) {
      const auto& u = f.reals(side + "_velocity");
      // A zero velocity on a fixed face is harmless (and is what a resolved case file holds).
      const bool moving = u[0] != 0.0 || u[1] != 0.0 || u[2] != 0.0;
      if (moving && f.string(side) != "moving_wall")
        f.fail(side + "_velocity", "is only used by a moving_wall face; set " + side +
                                       " = \"moving_wall\" or remove the key");
      if (u[std::size_t(a)] != 0.0)
        f.fail(side + "_velocity",
               "has a component normal to its face; box walls may only move "
               "tangentially (set component " +
                   std::to_string(a) + " to 0)");
      if (std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * std::sqrt(3.0) >=
          f.real("mach_limit"))
        f.fail(side + "_velocity", "exceeds fluid.mach_limit; lower the wall speed");
    }
  }
  const std::string an = f.string("analytic");
  const std::string in = f.string("initial");
  auto need_channel = [&](const std::string& key, const std::string& what) {
    const bool walls_y = f.string("y_low") != "periodic" && f.string("y_high") != "periodic";
    if (!walls_y || f.string("x_low") != "periodic" || f.string("z_low") != "periodic")
      f.fail(key, "needs walls on y_low and y_high and periodic x and z faces (" + what + ")");
  };
  if (an == "poiseuille" || in == "poiseuille") {
    const std::string key = an == "poiseuille" ? "analytic" : "initial";
    need_channel(key, "the channel of plane Poiseuille flow");
    const auto& g = f.reals("body_force");
    if (g[0] == 0.0 || g[1] != 0.0 || g[2] != 0.0)
      f.fail(key, "needs a body_force along x only, e.g. body_force = [1e-6, 0, 0]");
    if (f.string("y_low") == "moving_wall" || f.string("y_high") == "moving_wall")
      f.fail(key, "needs still walls; use analytic = \"couette\" for moving walls");
  }
  if (an == "couette" || in == "couette") {
    const std::string key = an == "couette" ? "analytic" : "initial";
    need_channel(key, "the channel of plane Couette flow");
    for (const char* side : {"y_low_velocity", "y_high_velocity"}) {
      const auto& u = f.reals(side);
      if (u[2] != 0.0) f.fail(side, "must be along x for the Couette solution (set z to 0)");
    }
    const auto& g = f.reals("body_force");
    if (g[0] != 0.0 || g[1] != 0.0 || g[2] != 0.0)
      f.fail("body_force", "must be zero for the Couette solution");
  }
  if (an == "taylor_green" || in == "taylor_green") {
    const std::string key = an == "taylor_green" ? "analytic" : "initial";
    for (int a = 0; a < 2; ++a)
      if (f.string(kFaceKeys[2 * a]) != "periodic")
        f.fail(key, "needs periodic x and y faces (the vortex is periodic in the x-y plane)");
    if (an == "taylor_green" && in != "taylor_green")
      f.fail("analytic", "needs initial = \"taylor_green\" (the decay starts from the vortex)");
    const auto& g = f.reals("body_force");
    if (g[0] != 0.0 || g[1] != 0.0 || g[2] != 0.0)
      f.fail("body_force", "must be zero for the Taylor-Green vortex");
  }
}

FluidSetup read_fluid_case(const coupling::Case& c) {
  const auto& f = c.table("fluid");
  FluidSetup s;
  s.params.grid = Grid(int(f.integer("nx")), int(f.integer("ny")), int(f.integer("nz")));
  s.params.collision = f.string("collision") == "trt" ? CollisionKind::Trt : CollisionKind::Bgk;
  s.params.tau = f.real("tau");
  s.params.trt_lambda = f.real("trt_lambda");
  const auto& g = f.reals("body_force");
  s.params.body_force = {g[0], g[1], g[2]};
  for (int k = 0; k < 6; ++k) {
    Face& face = s.params.faces.face[std::size_t(k)];
    face.kind = face_kind(f.string(kFaceKeys[k]));
    const auto& u = f.reals(std::string(kFaceKeys[k]) + "_velocity");
    if (face.kind == FaceKind::MovingWall) face.velocity = {u[0], u[1], u[2]};
  }
  if (s.params.faces.lees_edwards()) {
    s.params.faces.lees_edwards_velocity = f.real("shear_rate") * double(s.params.grid.ny);
    s.params.faces.lees_edwards_interpolation = f.string("lees_edwards_interpolation") == "linear"
                                                    ? LeesEdwardsInterpolation::Linear
                                                    : LeesEdwardsInterpolation::Cubic;
    s.params.faces.lees_edwards_offset_held = f.string("lees_edwards_offset") == "held";
  }
  s.precision = f.string("precision") == "float" ? Precision::Float : Precision::Double;
  s.initial = f.string("initial");
  const auto& u0 = f.reals("initial_velocity");
  s.initial_velocity = {u0[0], u0[1], u0[2]};
  s.tg_u0 = f.real("tg_u0");
  s.analytic = f.string("analytic");
  s.check_interval = f.integer("check_interval");
  s.mach_limit = f.real("mach_limit");
  s.mass_tolerance = f.real("mass_tolerance");
  s.threads = int(f.integer("threads"));
  return s;
}

InitialField FluidSetup::initial_field() const {
  const Grid g = params.grid;
  const double H = g.ny, nu_ = nu(), gx = params.body_force[0];
  const double ul = params.faces.at(1, 0).velocity[0], uh = params.faces.at(1, 1).velocity[0];
  const double gammadot = params.faces.lees_edwards_velocity / H;
  const analytic::TaylorGreen tg{tg_u0, double(g.nx), double(g.ny), nu_};
  const auto name = initial;
  const auto u0 = initial_velocity;
  return [=](int x, int y, int) {
    NodeState n;
    if (name == "uniform")
      n.u = u0;
    else if (name == "poiseuille")
      n.u = {analytic::poiseuille(y + 0.5, H, gx, nu_), 0.0, 0.0};
    else if (name == "couette")
      n.u = {analytic::couette(y + 0.5, H, ul, uh), 0.0, 0.0};
    else if (name == "shear")
      n.u = {analytic::uniform_shear(y + 0.5, H, gammadot), 0.0, 0.0};
    else if (name == "taylor_green") {
      n.rho = tg.rho(x + 0.5, y + 0.5, 0.0);
      n.u = {tg.ux(x + 0.5, y + 0.5, 0.0), tg.uy(x + 0.5, y + 0.5, 0.0), 0.0};
    }
    return n;
  };
}

}  // namespace lbfea::fluid
