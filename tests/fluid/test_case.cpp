// The [fluid] section: validation errors name the key and say what to do.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fluid_lbm/setup/fluid_case.hpp"

using namespace lbfea;

namespace {
std::filesystem::path write_case(const std::string& name, const std::string& fluid_body) {
  const auto dir = std::filesystem::temp_directory_path() / "lbfea_fluid_case_tests";
  std::filesystem::create_directories(dir);
  const auto path = dir / (name + ".toml");
  std::ofstream(path) << "[run]\nsteps = 10\n\n[fluid]\nnx = 4\nny = 4\nnz = 4\n" << fluid_body;
  return path;
}
std::string load_error(const std::filesystem::path& p) {
  try {
    const auto c = coupling::Case::load(p, fluid::fluid_schema());
    fluid::check_fluid_case(c);
  } catch (const coupling::InputError& e) {
    return e.what();
  }
  return {};
}
}  // namespace

// Guards the face-pair rule: a periodic axis must be periodic on both faces.
TEST(FluidCase, HalfPeriodicAxisIsAnError) {
  const auto msg = load_error(write_case("half_periodic", "x_low = \"wall\"\n"));
  EXPECT_NE(msg.find("fluid.x_low"), std::string::npos) << msg;
  EXPECT_NE(msg.find("periodic"), std::string::npos) << msg;
}

// Guards the tangential-wall rule: a wall velocity normal to its face is refused.
TEST(FluidCase, NormalWallVelocityIsAnError) {
  const auto msg = load_error(write_case(
      "normal_wall",
      "y_low = \"moving_wall\"\ny_high = \"wall\"\ny_low_velocity = [0.0, 0.01, 0.0]\n"));
  EXPECT_NE(msg.find("y_low_velocity"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tangential"), std::string::npos) << msg;
}

// Guards the schema range: tau <= 1/2 is refused with the reason.
TEST(FluidCase, TauAtOneHalfIsAnError) {
  const auto msg = load_error(write_case("tau", "tau = 0.5\n"));
  EXPECT_NE(msg.find("tau"), std::string::npos) << msg;
}

// Guards an analytic check's preconditions: Poiseuille needs walls on the y faces.
TEST(FluidCase, PoiseuilleWithoutWallsIsAnError) {
  const auto msg = load_error(
      write_case("poiseuille_nowalls", "analytic = \"poiseuille\"\nbody_force = [1e-6, 0, 0]\n"));
  EXPECT_NE(msg.find("analytic"), std::string::npos) << msg;
  EXPECT_NE(msg.find("y_low"), std::string::npos) << msg;
}

// Guards the Lees-Edwards rules (paper 2.6): the shear faces are the y pair, with x and z
// periodic, a shear rate, and no prescribed particles (coupled particles cross the faces; the
// fluid's own prescribed motions do not); each refusal names the key to change.
TEST(FluidCase, LeesEdwardsMisuseNamesTheKey) {
  const std::string pair = "y_low = \"lees_edwards\"\ny_high = \"lees_edwards\"\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"x_low = \"lees_edwards\"\nx_high = \"lees_edwards\"\n", "fluid.x_low"},
      {"y_low = \"lees_edwards\"\ny_high = \"wall\"\nshear_rate = 1e-3\n", "fluid.y_high"},
      {pair, "fluid.shear_rate"},
      {pair + "shear_rate = 1e-3\nz_low = \"wall\"\nz_high = \"wall\"\n", "fluid.z_low"},
      {pair + "shear_rate = 0.2\n", "mach_limit"},
      {"shear_rate = 1e-3\n", "fluid.shear_rate"},
      {"lees_edwards_interpolation = \"linear\"\n", "fluid.lees_edwards_interpolation"},
      {"lees_edwards_offset = \"held\"\n", "fluid.lees_edwards_offset"},
      {"analytic = \"uniform_shear\"\n", "fluid.analytic"},
      {pair + "shear_rate = 1e-3\nanalytic = \"uniform_shear\"\n", "initial = \"shear\""},
      {pair + "shear_rate = 1e-3\n[[fluid.particle]]\nshape = \"sphere\"\nradius = 1.5\n"
              "centre = [2.0, 2.0, 2.0]\n",
       "not implemented yet"},
  };
  int k = 0;
  for (const auto& [body, expected] : cases) {
    const auto msg = load_error(write_case("lees_edwards_" + std::to_string(k++), body));
    EXPECT_NE(msg.find(expected), std::string::npos) << body << "\n-> " << msg;
  }
}

// Guards the shipped cases: they validate and translate to the parameters they state.
TEST(FluidCase, ShippedCasesValidate) {
  for (const char* name : {"poiseuille", "couette", "taylor_green"}) {
    const auto path =
        std::filesystem::path(LBFEA_SOURCE_DIR) / "cases" / (std::string(name) + ".toml");
    EXPECT_EQ(load_error(path), "") << name;
  }
  const auto c = coupling::Case::load(
      std::filesystem::path(LBFEA_SOURCE_DIR) / "cases/poiseuille.toml", fluid::fluid_schema());
  const auto s = fluid::read_fluid_case(c);
  EXPECT_EQ(s.params.collision, fluid::CollisionKind::Trt);
  EXPECT_DOUBLE_EQ(s.params.trt_lambda, 3.0 / 16.0);
}
