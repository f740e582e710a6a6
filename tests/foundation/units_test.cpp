// Physical units in case files (issue 15, docs/units.md): unit strings parse to SI by their
// definitions, [units] fixes dx, dt and the mass unit, dimensioned keys convert to lattice units
// and back, the dimensionless groups match hand computation for the paper's RBC (3.6, 4.2), and
// every bad input (unknown unit, wrong dimension, no scale, tau <= 1/2, Mach > 0.1, two
// inconsistent styles) is an InputError naming the key.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/units/dimensionless.hpp"
#include "coupling_protocol/units/lattice_units.hpp"
#include "coupling_protocol/units/physical_units.hpp"

using namespace lbfea::coupling;
namespace dim = lbfea::coupling::units::dim;
namespace fs = std::filesystem;

namespace {

// Relative tolerance for values that are products of a few exact decimal factors: round-off.
constexpr double kRoundOff = 1e-12;

Schema units_schema() {
  Schema s = Schema::with_common_sections();
  auto& f = s.section("fluid", "test fluid");
  f.integer("ny").def(32);
  f.real("tau").def(0.8).greater_than(0.5, "viscosity would be negative");
  f.real("shear_rate").def(0.0).dimension(dim::Rate);
  f.string("y_low").def("periodic");
  f.reals("y_high_velocity").def(std::vector<double>{0, 0, 0}).length(3).dimension(dim::Velocity);
  f.real("count").def(0.0);  // no dimension: a unit string is a type error
  auto& t = s.section("particle", "repeated").repeated();
  t.real("diameter").required().dimension(dim::Length);
  t.real("membrane_shear_modulus").def(0.0).dimension(dim::Tension);
  return s;
}

fs::path write_case(const std::string& name, const std::string& text) {
  fs::path dir = fs::temp_directory_path() / ("lbfea_units_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::path p = dir / (name + ".toml");
  std::ofstream(p) << text;
  return p;
}

std::string load_error(const std::string& name, const std::string& text) {
  try {
    Case::load(write_case(name, text), units_schema());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// The paper's RBC scene (3.6): D = 7.8 um = 24 lattice units, plasma 1.2 cP at 1.025 g/cm^3.
const std::string kPaperUnits =
    "[run]\nsteps = 1\n"
    "[units]\nreference_length = \"7.8 um\"\nreference_lattice_length = 24\n"
    "viscosity = \"1.2 cP\"\ndensity = \"1.025 g/cm^3\"\n";

// By hand: dx = 7.8e-6 / 24 = 3.25e-7 m; nu = 1.2e-3 Pa s / 1025 kg/m^3 = 1.170732e-6 m^2/s;
// at tau = 1, nu_lattice = 1/6, so dt = (1/6) dx^2 / nu = 1.503689e-8 s.
const double kDx = 3.25e-7;
const double kNu = 1.2e-3 / 1025.0;
const double kDt = (1.0 / 6.0) * kDx * kDx / kNu;

}  // namespace

TEST(Units, UnitStringsParseToSIByTheirDefinitions) {
  // 1 cP = 1e-3 Pa s; 1 dyn = 1e-5 N, so 1 dyn/cm = 1e-3 N/m and 1 dyn cm = 1e-7 J; 1 g/cm^3 =
  // 1000 kg/m^3.
  auto q = units::parse_quantity("1.2 cP");
  EXPECT_NEAR(q.si, 1.2e-3, 1.2e-3 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Viscosity);
  q = units::parse_quantity("5.7e-3 dyn/cm");
  EXPECT_NEAR(q.si, 5.7e-6, 5.7e-6 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Tension);
  q = units::parse_quantity("2.2e-12 dyn cm");
  EXPECT_NEAR(q.si, 2.2e-19, 2.2e-19 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Energy);
  q = units::parse_quantity("7.8 um");
  EXPECT_NEAR(q.si, 7.8e-6, 7.8e-6 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Length);
  q = units::parse_quantity("1000 1/s");
  EXPECT_DOUBLE_EQ(q.si, 1000.0);
  EXPECT_EQ(q.dim, dim::Rate);
  EXPECT_EQ(units::parse_quantity("1000/s").dim, dim::Rate);
  q = units::parse_quantity("1.025 g/cm^3");
  EXPECT_NEAR(q.si, 1025.0, 1025.0 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Density);
  q = units::parse_quantity("1.7e3 dyn/cm^2");  // the platelet's E (issue 15): 170 Pa
  EXPECT_NEAR(q.si, 170.0, 170.0 * kRoundOff);
  EXPECT_EQ(q.dim, dim::Stress);
  EXPECT_EQ(units::parse_quantity("1 kg/m s").dim, dim::Viscosity);  // after '/' all below
}

TEST(Units, MalformedUnitStringsSayWhy) {
  // Each failure names what is wrong so the loader can pass it on.
  auto why = [](const std::string& s) {
    try {
      units::parse_quantity(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(parsed)");
  };
  EXPECT_NE(why("1.2 cPs").find("unknown unit \"cPs\""), std::string::npos);
  EXPECT_NE(why("cP").find("does not start with a number"), std::string::npos);
  EXPECT_NE(why("24").find("has no unit"), std::string::npos);
  EXPECT_NE(why("1 m/s/s").find("two '/'"), std::string::npos);
  EXPECT_NE(why("1 m^x").find("power"), std::string::npos);
}

TEST(Units, PaperScalesFromReferenceLengthAndViscosity) {
  // dx, dt and the mass unit rho dx^3 against the hand values above; the legacy reporting keys
  // are filled with them. (Without [fluid] dt would use the fluid's default tau 0.8.)
  Case c = Case::load(write_case("scales", kPaperUnits + "[fluid]\ntau = 1.0\n"), units_schema());
  const auto& s = c.scales();
  ASSERT_TRUE(s.physical);
  EXPECT_NEAR(s.dx_m, kDx, kDx * kRoundOff);
  EXPECT_NEAR(s.dt_s, kDt, kDt * kRoundOff);
  EXPECT_NEAR(s.dt_s, 1.503689e-8, 1e-14);  // the number written in cases/rbc_units.toml
  EXPECT_NEAR(s.mass_kg(), 1025.0 * kDx * kDx * kDx, 1e-29);
  EXPECT_DOUBLE_EQ(c.table("units").real("dt_s"), s.dt_s);
  EXPECT_TRUE(c.table("units").given("dt_s"));
}

TEST(Units, KeysWithUnitsConvertToLatticeUnitsAndShowTheirInput) {
  // shear_rate 50 1/s -> 50 dt; a membrane modulus 5.7e-3 dyn/cm -> G_S dt^2 / (rho dx^3);
  // a diameter 7.8 um -> 24. The resolved case shows the input next to the lattice value.
  Case c = Case::load(
      write_case("convert", kPaperUnits + "[fluid]\ntau = 1.0\nshear_rate = \"50 1/s\"\n"
                                          "y_high_velocity = [\"0.26 mm/s\", 0, 0]\n"
                                          "[[particle]]\ndiameter = \"7.8 um\"\n"
                                          "membrane_shear_modulus = \"5.7e-3 dyn/cm\"\n"),
      units_schema());
  const auto& f = c.table("fluid");
  EXPECT_NEAR(f.real("shear_rate"), 50.0 * kDt, 50.0 * kDt * kRoundOff);
  EXPECT_NEAR(f.reals("y_high_velocity")[0], 0.26e-3 * kDt / kDx, 1e-17);
  EXPECT_EQ(f.physical("shear_rate"), "\"50 1/s\"");  // as TOML text
  const auto& p = c.tables("particle").at(0);
  EXPECT_NEAR(p.real("diameter"), 24.0, 24.0 * kRoundOff);
  const double G = 5.7e-6 * kDt * kDt / (1025.0 * kDx * kDx * kDx);
  EXPECT_NEAR(p.real("membrane_shear_modulus"), G, G * kRoundOff);
  EXPECT_NE(c.resolved_toml().find("# from \"50 1/s\""), std::string::npos);
  EXPECT_NE(c.resolved_toml().find("# physical scales: dx = 3.25e-07 m"), std::string::npos);
  // The resolved file loads back to the same lattice values (it states dx_m, dt_s beside dx).
  Case d = Case::load(write_case("convert_again", c.resolved_toml()), units_schema());
  EXPECT_DOUBLE_EQ(d.table("fluid").real("shear_rate"), f.real("shear_rate"));
  EXPECT_DOUBLE_EQ(d.tables("particle").at(0).real("diameter"), p.real("diameter"));
}

TEST(Units, LatticeToPhysicalToLatticeRoundTrips) {
  // Every named dimension: lattice -> SI -> lattice returns the value to round-off.
  units::Scales s{kDx, kDt, 1025.0, true};
  for (auto d :
       {dim::Length, dim::Time, dim::Rate, dim::Velocity, dim::Acceleration, dim::Density,
        dim::Viscosity, dim::Stress, dim::Tension, dim::Energy, dim::ForceDensity, dim::Force}) {
    const double lattice = 0.0123;
    const double back = s.to_lattice({s.to_si(lattice, d), d});
    EXPECT_NEAR(back, lattice, lattice * kRoundOff) << units::symbol(d);
  }
  // The viscosity of tau = 1 is the plasma's 1.2 cP by construction.
  EXPECT_NEAR(s.to_si(units::dynamic_viscosity(1.0), dim::Viscosity), 1.2e-3, 1.2e-3 * 1e-10);
}

TEST(Units, DtInsteadOfTauDerivesTau) {
  // units.dt = kDt gives tau = 1/2 + 3 nu dt / dx^2 = 1 (to round-off), written into fluid.tau.
  char dt[64];
  std::snprintf(dt, sizeof dt, "%.17g s", kDt);
  Case c = Case::load(write_case("dt",
                                 "[run]\nsteps = 1\n[units]\ndx = \"0.325 um\"\n"
                                 "viscosity = \"1.2 cP\"\ndt = \"" +
                                     std::string(dt) + "\"\n[fluid]\n"),
                      units_schema());
  EXPECT_NEAR(c.table("fluid").real("tau"), 1.0, 1e-12);
  EXPECT_NE(c.table("fluid").where("tau").find("units.dt"), std::string::npos);
}

TEST(Units, DimensionlessGroupsOfThePapersRbc) {
  // Ca_G = mu gammadot a / G_S with the paper's plasma 1.2 cP, G_S = 5.7e-3 dyn/cm and a = the
  // major radius 3.9 um: at 15 1/s, 1.2e-3 * 15 * 3.9e-6 / 5.7e-6 = 0.012316. The paper's 4.2
  // quotes Ca_G = 0.011 at 15 1/s and 0.047 at 64 1/s: its ratio, 4.27, is the shear rates' 64/15
  // = 4.27 (Ca_G is linear in gammadot), but its size implies a = 0.011 * 5.7e-6 / (1.2e-3 * 15)
  // = 3.48 um, 11 % below D/2 (docs/units.md).
  EXPECT_NEAR(units::capillary_number(1.2e-3, 15.0, 3.9e-6, 5.7e-6), 0.0123158, 1e-6);
  EXPECT_NEAR(0.047 / 0.011, 64.0 / 15.0, 0.03);  // the paper's two digits
  EXPECT_NEAR(0.011 * 5.7e-6 / (1.2e-3 * 15.0), 3.483e-6, 1e-9);
  // The same in lattice units (the groups are ratios): a = 12, gammadot = 15 dt, mu(tau = 1) = 1/6.
  units::Scales s{kDx, kDt, 1025.0, true};
  const double G = s.to_lattice({5.7e-6, dim::Tension});
  EXPECT_NEAR(units::capillary_number(1.0 / 6.0, 15.0 * kDt, 12.0, G), 0.0123158, 1e-6);
  // Re_p = rho gammadot a^2 / mu = 1025 * 50 * (3.9e-6)^2 / 1.2e-3 = 6.496e-4 (cases/rbc_units).
  EXPECT_NEAR(units::particle_reynolds_number(1025.0, 50.0, 3.9e-6, 1.2e-3), 6.4959e-4, 1e-8);
  EXPECT_NEAR(units::particle_reynolds_number(1.0, 50.0 * kDt, 12.0, 1.0 / 6.0), 6.4959e-4, 1e-8);
  // Mach = U / c_s: U = 0.1 / sqrt(3) is Mach 0.1.
  EXPECT_NEAR(units::mach_number(0.1 / std::sqrt(3.0)), 0.1, kRoundOff);
}

TEST(Units, UnknownUnitNamesTheKey) {
  auto e = load_error("unknown", kPaperUnits + "[fluid]\nshear_rate = \"50 1/sec\"\n");
  EXPECT_NE(e.find("unknown.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("fluid.shear_rate = \"50 1/sec\""), std::string::npos) << e;
  EXPECT_NE(e.find("unknown unit \"sec\""), std::string::npos) << e;
}

TEST(Units, WrongDimensionNamesTheKeyAndTheDimension) {
  auto e = load_error("wrongdim", kPaperUnits + "[fluid]\nshear_rate = \"50 cP\"\n");
  EXPECT_NE(e.find("fluid.shear_rate = \"50 cP\" is a dynamic viscosity"), std::string::npos) << e;
  EXPECT_NE(e.find("e.g. \"1 1/s\""), std::string::npos) << e;
  // A key without a dimension takes no unit.
  e = load_error("nodim", kPaperUnits + "[fluid]\ncount = \"3 um\"\n");
  EXPECT_NE(e.find("fluid.count = \"3 um\" is a string"), std::string::npos) << e;
}

TEST(Units, AUnitWithoutPhysicalScalesIsAnError) {
  auto e = load_error("noscale", "[run]\nsteps = 1\n[fluid]\nshear_rate = \"50 1/s\"\n");
  EXPECT_NE(e.find("noscale.toml:4: fluid.shear_rate = \"50 1/s\" has a unit but [units] sets no "
                   "physical scale"),
            std::string::npos)
      << e;
  e = load_error("notime", "[run]\nsteps = 1\n[units]\ndx = \"1 um\"\n");
  EXPECT_NE(e.find("units.dx = \"1 um\" sets a length but no time scale"), std::string::npos) << e;
}

TEST(Units, DtThatGivesTauAtMostOneHalfIsAnError) {
  // 3 nu dt / dx^2 below the double's resolution of 1/2: tau rounds to 1/2.
  auto e = load_error("tau",
                      "[run]\nsteps = 1\n[units]\ndx = \"0.325 um\"\n"
                      "viscosity = \"1.2 cP\"\ndt = \"1e-30 s\"\n[fluid]\n");
  EXPECT_NE(e.find("tau.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("units.dt = \"1e-30 s\""), std::string::npos) << e;
  EXPECT_NE(e.find("not above 1/2"), std::string::npos) << e;
  EXPECT_NE(e.find("a larger units.dt or a smaller dx"), std::string::npos) << e;
  // fluid.tau <= 1/2 with units.viscosity: no dt follows.
  e = load_error("tau2", kPaperUnits + "[fluid]\ntau = 0.5\n");
  EXPECT_NE(e.find("units.viscosity = \"1.2 cP\" fixes dt"), std::string::npos) << e;
}

TEST(Units, MachAboveTheLimitNamesTheKey) {
  // Lees-Edwards shear 1e5 1/s over ny = 32: U = 1e5 dt 16 = 0.0241 lattice, Mach 0.0417 (ok);
  // 1e6 1/s gives Mach 0.417 > 0.1.
  const std::string le = kPaperUnits + "[fluid]\ntau = 1.0\ny_low = \"lees_edwards\"\n";
  Case ok = Case::load(write_case("mach_ok", le + "shear_rate = \"1e5 1/s\"\n"), units_schema());
  EXPECT_NO_THROW(units::check_mach(ok));
  EXPECT_NEAR(units::case_mach_number(ok), 1e5 * kDt * 16.0 * std::sqrt(3.0), 1e-12);
  Case bad = Case::load(write_case("mach", le + "shear_rate = \"1e6 1/s\"\n"), units_schema());
  try {
    units::check_mach(bad);
    FAIL() << "Mach 0.42 accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mach.toml:"), std::string::npos) << m;
    EXPECT_NE(m.find("fluid.shear_rate"), std::string::npos) << m;
    EXPECT_NE(m.find("above units.max_mach = 0.1"), std::string::npos) << m;
    EXPECT_NE(m.find("smaller units.dx"), std::string::npos) << m;
  }
}

TEST(Units, InconsistentStylesAreAnError) {
  // dx_m beside reference_length must agree; fluid.tau beside units.dt must agree.
  auto e = load_error("styles", kPaperUnits + "dx_m = 1e-6\n");
  EXPECT_NE(e.find("units.dx_m = 1e-06 disagrees with the physical [units]"), std::string::npos)
      << e;
  e = load_error("styles2",
                 "[run]\nsteps = 1\n[units]\ndx = \"0.325 um\"\nviscosity = \"1.2 cP\"\n"
                 "dt = \"1e-8 s\"\n[fluid]\ntau = 1.0\n");
  EXPECT_NE(e.find("give units.dt or fluid.tau, not both"), std::string::npos) << e;
  // Legacy reporting keys alone stay as they were: no physical scale, no conversion.
  Case c =
      Case::load(write_case("legacy", "[run]\nsteps = 1\n[units]\ndt_s = 2e-8\n"), units_schema());
  EXPECT_FALSE(c.scales().physical);
  EXPECT_DOUBLE_EQ(c.table("units").real("dt_s"), 2e-8);
}
