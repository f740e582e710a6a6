// bin/lbfea-fluid started as a user would, on the shipped cases and on bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include "../common/xdmf_structure.hpp"
#include "fluid_executable.hpp"

namespace fs = std::filesystem;

namespace {
using lbfea::fluid::test::fresh_dir;
using lbfea::fluid::test::kCases;
using lbfea::fluid::test::summary;
int run(const std::string& args) {
  return lbfea::fluid::test::run_fluid(args);
}
}  // namespace

// Guards the Poiseuille case end to end: status ok, and relative_error within the case's stated
// bound 1e-9.
TEST(FluidExecutable, PoiseuilleCaseReportsRoundOffError) {
  const auto out = fresh_dir("poiseuille");
  ASSERT_EQ(run((kCases / "poiseuille.toml").string() + " --out " + out.string()), 0);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_LT(s["metrics"]["relative_error"].get<double>(), 1e-9);
  EXPECT_GT(s["metrics"]["mlups"].get<double>(), 0.0);
}

// Guards the Couette case end to end (bound stated in the case: 1e-9).
TEST(FluidExecutable, CouetteCaseReportsRoundOffError) {
  const auto out = fresh_dir("couette");
  ASSERT_EQ(run((kCases / "couette.toml").string() + " --out " + out.string()), 0);
  EXPECT_LT(summary(out)["metrics"]["relative_error"].get<double>(), 1e-9);
}

// Guards the Lees-Edwards cases end to end (paper 2.6), with the bounds their files state: the
// uniform shear at round-off (1e-12) and mass exact to round-off; the start-up within its stated
// 1.2e-3 (+5 %: the figure is the measured error at ny = 32, a change beyond that is a change of
// the method).
TEST(FluidExecutable, LeesEdwardsCasesMeetTheirStatedBounds) {
  const auto shear = fresh_dir("lees_edwards_shear");
  ASSERT_EQ(run((kCases / "lees_edwards_shear.toml").string() + " --out " + shear.string()), 0);
  const auto s = summary(shear);
  EXPECT_LT(s["metrics"]["relative_error"].get<double>(), 1e-12);
  EXPECT_LT(std::abs(s["metrics"]["mass_relative_change"].get<double>()), 1e-13);
  const auto startup = fresh_dir("shear_startup");
  ASSERT_EQ(run((kCases / "shear_startup.toml").string() + " --out " + startup.string()), 0);
  EXPECT_LT(summary(startup)["metrics"]["relative_error"].get<double>(), 1.2e-3 * 1.05);
}

// Guards the Taylor-Green case end to end, and its output: one HDF5 file per output step plus
// the XDMF series (bound stated in the case: 0.5 %).
TEST(FluidExecutable, TaylorGreenCaseWritesSeriesAndViscosity) {
  const auto out = fresh_dir("taylor_green");
  ASSERT_EQ(run((kCases / "taylor_green.toml").string() + " --out " + out.string()), 0);
  const auto s = summary(out);
  EXPECT_LT(s["metrics"]["relative_error"].get<double>(), 0.005);
  for (const char* f :
       {"fields_00000000.h5", "fields_00000500.h5", "fields_00001000.h5", "fields.xmf"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  // One Uniform grid per output step, nothing nested, density and velocity in each (issue 17).
  const auto st = lbfea::test::scan_xdmf_file(out / "fields.xmf");
  EXPECT_TRUE(st.ok()) << st.error;
  ASSERT_EQ(st.steps.size(), 5u);  // steps 0, 250, ..., 1000
  EXPECT_EQ(st.steps[3].time, "750");
  for (const auto& step : st.steps) {
    EXPECT_EQ(step.grids_inside, 0);
    EXPECT_EQ(step.attributes, (std::vector<std::string>{"density", "velocity"}));
  }
  EXPECT_EQ(st.steps[3].hdf_paths, (std::vector<std::string>{"fields_00000750.h5:/density",
                                                             "fields_00000750.h5:/velocity"}));
}

// Guards the blow-up path: a vortex at tau -> 1/2 and high speed trips the Mach check; exit 3,
// summary "unstable" naming the check, and the last fields written.
TEST(FluidExecutable, BlowUpStopsWithExitThreeAndFields) {
  const auto out = fresh_dir("blowup");
  const int rc = run((kCases / "taylor_green.toml").string() + " --out " + out.string() +
                     " --set fluid.nx=16 --set fluid.ny=16 --set fluid.tau=0.5000001"
                     " --set fluid.tg_u0=0.28 --set fluid.check_interval=10 --steps 5000");
  EXPECT_EQ(rc, 3);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "unstable");
  EXPECT_NE(s["message"].get<std::string>().find("node ("), std::string::npos);
  bool found = false;
  for (const auto& e : fs::directory_iterator(out))
    found = found || e.path().filename().string().find("_unstable.h5") != std::string::npos;
  EXPECT_TRUE(found);
}

// Guards bad input: exit 2 and nothing run.
TEST(FluidExecutable, BadInputExitsWithTwo) {
  const auto out = fresh_dir("bad");
  EXPECT_EQ(
      run((kCases / "couette.toml").string() + " --out " + out.string() + " --set fluid.tau=0.4"),
      2);
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

// Guards the membrane case end to end: status ok, the outward force within the case's stated 1 %
// of Delta p x area, fluids at rest, and the particle meshes written beside the fields.
TEST(FluidExecutable, MembranePressureCaseReportsForceAndWritesMeshes) {
  const auto out = fresh_dir("membrane_pressure");
  ASSERT_EQ(run((kCases / "membrane_pressure.toml").string() + " --out " + out.string()), 0);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_LT(s["metrics"]["relative_error"].get<double>(), 0.01);
  EXPECT_LT(s["metrics"]["max_mach"].get<double>(), 1e-12);
  EXPECT_EQ(s["metrics"]["particles"].size(), 1u);
  for (const char* f : {"particles_00000200.h5", "particles.xmf", "fields_00000200.h5"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Both series with one Uniform grid per step and nothing nested (issue 17).
  for (const char* f : {"particles.xmf", "fields.xmf"}) {
    const auto st = lbfea::test::scan_xdmf_file(out / f);
    EXPECT_TRUE(st.ok()) << f << ": " << st.error;
  }
  const auto p = lbfea::test::scan_xdmf_file(out / "particles.xmf");
  ASSERT_FALSE(p.steps.empty());
  EXPECT_EQ(p.steps.back().attributes,
            (std::vector<std::string>{"velocity", "link_force", "particle"}));
}

// Guards the periodic-array drag case end to end: the sphere carries the body force
// (force_balance_error < 1e-4 at steady state), no mass bookkeeping error (round-off), and, as a
// regression against the value the case file states (relative_error 0.015 at this position), the
// drag factor within 2 % of K(phi): the case's position-to-position spread at R = 4 is 6 %, so a
// change beyond 2 % here is a change of the method, not of luck.
TEST(FluidExecutable, PeriodicSphereDragCaseReportsDragFactor) {
  const auto out = fresh_dir("sphere_drag_periodic");
  ASSERT_EQ(run((kCases / "sphere_drag_periodic.toml").string() + " --out " + out.string()), 0);
  const auto m = summary(out)["metrics"];
  EXPECT_LT(m["force_balance_error"].get<double>(), 1e-4);
  EXPECT_LT(m["relative_error"].get<double>(), 0.02);
  EXPECT_LT(std::abs(m["mass_bookkeeping_error"].get<double>()), 1e-12);
}

// Guards particle input checks: keys that only make sense for another kind of particle are
// rejected with exit 2 (interior_density on a solid particle) before anything runs.
TEST(FluidExecutable, ParticleKeyForTheWrongKindExitsWithTwo) {
  const auto dir = fresh_dir("bad_particle");
  fs::create_directories(dir);
  const auto file = dir / "bad_particle.toml";
  std::ofstream(file)
      << "[run]\nsteps = 10\n[fluid]\nnx = 12\nny = 12\nnz = 12\n"
         "[[fluid.particle]]\nkind = \"solid\"\nradius = 3.0\ncentre = [6.0, 6.0, 6.0]\n"
         "interior_density = 1.1\n";
  EXPECT_EQ(run(file.string() + " --out " + (dir / "out").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
}

namespace {
// The cases below run through the front end a user types, `lbfea run CASE --out DIR`.
const fs::path kLbfea = fs::path(LBFEA_BINARY_DIR) / "bin" / "lbfea";
int run_lbfea(const fs::path& c, const fs::path& out) {
  const std::string cmd = kLbfea.string() + " run " + c.string() + " --out " + out.string() +
                          " --quiet > /dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

// Guards the translating-sphere case against what its first comment states. Expectation: Galilean
// invariance, the moving sphere feels the drag of a fixed one in a simple-cubic array, Hasimoto
// (1959) / Sangani & Acrivos (1982) K(phi) (summary reference). Bounds: relative_error < 5 %, the
// resolution error of bounce-back at R = 4 (fixed sphere over sub-lattice positions: mean error
// 3.3 %, fluid_lbm/README.md), and the hydrodynamic radius within half a spacing of the mesh
// radius (bounce-back's wall lies between the last fluid and the first solid node); at steady
// state in the sphere's frame it carries the body force on the fluid (force_balance_error < 1e-3,
// the transient left after 8000 steps); mass bookkeeping with refill is exact (round-off 1e-12).
// Would fail if the moving-wall term of (2.14) had the wrong sign or factor (the drag would change
// by O(U_p / U) ~ 100 %), if refill added the wrong density (mass bookkeeping), or if the drag
// were not Galilean invariant (K measured in the lab frame instead of relative to the sphere).
TEST(FluidExecutable, TranslatingSphereCaseFeelsTheArrayDrag) {
  const auto out = fresh_dir("sphere_translating");
  ASSERT_EQ(run_lbfea(kCases / "sphere_translating.toml", out), 0);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  const auto& m = s["metrics"];
  std::printf(
      "sphere_translating: K %.4f vs K(phi) %.4f (relative_error %.4f), a_h - a %.3f, "
      "force_balance_error "
      "%.2e, mass_bookkeeping_error %.2e\n",
      m["drag_factor"].get<double>(), m["reference"].get<double>(),
      m["relative_error"].get<double>(), m["hydrodynamic_radius_minus_mesh_radius"].get<double>(),
      m["force_balance_error"].get<double>(), m["mass_bookkeeping_error"].get<double>());
  EXPECT_NEAR(m["reference"].get<double>(), 1.8314, 1e-4);  // K(0.0194), the value the case states
  EXPECT_LT(m["relative_error"].get<double>(), 0.05);
  EXPECT_LT(std::abs(m["hydrodynamic_radius_minus_mesh_radius"].get<double>()), 0.5);
  EXPECT_LT(m["force_balance_error"].get<double>(), 1e-3);
  EXPECT_LT(std::abs(m["mass_bookkeeping_error"].get<double>()), 1e-12);
  EXPECT_GT(m["mass_added"].get<double>(), 0.0);  // it moved: nodes were uncovered and refilled
  fs::remove_all(out);
}

// Guards the translating, spinning membrane case against its first comment: the enclosed node
// count follows the mesh volume within 3 % at every step (one node per unit volume; the
// lattice-point discrepancy of a ball is of order R^(3/2) = 15 nodes = 1.6 % at R = 6, the bound
// about twice that), and the fluid mass is conserved to round-off with no refill (a membrane's
// (2.14) terms cancel pairwise; 1e-12 relative). Also that it moved as prescribed: centre at
// start + U t. Would fail if the inside flags were not recomputed as the membrane moves (the count
// would stay while the particle leaves its nodes: mass and tau follow the wrong nodes) or were
// computed for the wrong position, or if a membrane link refilled or removed mass.
TEST(FluidExecutable, TranslatingMembraneCaseKeepsVolumeAndMass) {
  const auto out = fresh_dir("membrane_translating");
  ASSERT_EQ(run_lbfea(kCases / "membrane_translating.toml", out), 0);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  const auto& m = s["metrics"];
  const auto& p = m["particles"][0];
  std::printf(
      "membrane_translating: enclosed %lld .. %lld vs mesh volume %.1f (worst %.4f), "
      "mass_bookkeeping_error %.2e\n",
      p["enclosed_nodes_range"][0].get<long long>(), p["enclosed_nodes_range"][1].get<long long>(),
      p["mesh_volume"].get<double>(), m["enclosed_vs_mesh_volume"].get<double>(),
      m["mass_bookkeeping_error"].get<double>());
  EXPECT_LT(m["enclosed_vs_mesh_volume"].get<double>(), 0.03);
  EXPECT_LT(std::abs(m["mass_bookkeeping_error"].get<double>()), 1e-12);
  EXPECT_EQ(m["mass_added"].get<double>(), 0.0);
  EXPECT_EQ(m["mass_removed"].get<double>(), 0.0);
  const double t = double(s["steps"].get<long>());
  const auto& c = p["centre"];
  EXPECT_NEAR(c[0].get<double>(), 12.0 + 0.01 * t, 1e-9);
  EXPECT_NEAR(c[1].get<double>(), 12.0 + 0.005 * t, 1e-9);
  fs::remove_all(out);
}

// Paper 3.4 reduced for CI (the full case, R = 10, and its lattice-offset average are
// scripts/validate-approach's; docs/validation/approach_table.md): cases/approaching_spheres.toml
// at R = 5 (mesh_frequency 3, l_FEA 1.8) in a 50 x 36 x 36 box, closing at 0.004 each from gap 8 to
// 0.1. Where the lattice resolves the gap (gap >= 1 lattice unit, 0.2 R .. R) the total force is
// within 5 % of the exact resistance plus C_wall (measured: 3.7 % at gap 1, under 2.7 % above;
// bounce-back's resolution error at R = 5 is of that order, fluid_lbm/README.md); the near-contact
// part is zero above a diagonal link (sqrt 2) and positive below one link, and it grows as the gap
// closes; the mass bookkeeping (with what the links pump through the gap) holds to round-off.
// Below one lattice unit this one position's total is 19-35 % low at this resolution (it dips from
// gap 1 to 0.35: the fluid's part falls as the last lattice node leaves the gap faster than the
// model's part grows): reported, not bounded. The 5 % for g_c < gap < R/2 is for the mean
// over positions at R = 10: ApproachValidation (tests/fluid/test_approach_validation.cpp) and the
// validation table.
TEST(FluidExecutable, ApproachingSpheresReduced) {
  const auto out = fresh_dir("approaching_spheres");
  std::string sets;
  for (const char* s :
       {"fluid.nx=50", "fluid.ny=36", "fluid.nz=36", "fluid.particle[0].radius=5.0",
        "fluid.particle[1].radius=5.0", "fluid.particle[0].mesh_frequency=3",
        "fluid.particle[1].mesh_frequency=3", "fluid.particle[0].centre=[16.0,18.0,18.0]",
        "fluid.particle[1].centre=[34.0,18.0,18.0]", "fluid.particle[0].velocity=[0.004,0,0]",
        "fluid.particle[1].velocity=[-0.004,0,0]", "run.steps=990"})
    sets += std::string(" --set ") + s;
  ASSERT_EQ(run((kCases / "approaching_spheres.toml").string() + sets + " --out " + out.string()),
            0);
  const auto s = summary(out);
  const auto& m = s["metrics"];
  ASSERT_EQ(m["analytic"], "approaching_spheres");
  double last_contact = -1.0;
  // Rows run from the smallest gap up.
  for (const auto& row : m["approach"]) {
    const double gap = row[0], contact = row[2], total = row[3], err = row[6];
    std::printf("gap %5.3f  fluid %.4f  near-contact %.4f  total %.4f  error %+.3f\n", gap,
                row[1].get<double>(), contact, total, err);
    if (gap >= 1.0) {
      EXPECT_LT(std::abs(err), 0.05) << "gap " << gap;
    }
    if (gap >= 1.5) {
      EXPECT_EQ(contact, 0.0) << "gap " << gap;
    }
    if (gap < 1.0) {
      EXPECT_GT(contact, 0.0) << "gap " << gap;
    }
    if (last_contact >= 0.0 && gap < 1.0) {
      EXPECT_LT(contact, last_contact) << "gap " << gap;
    }
    last_contact = contact;
    (void)total;
  }
  EXPECT_LT(std::abs(m["mass_bookkeeping_error"].get<double>()), 1e-12);
  EXPECT_LT(m["mass_by_links"].get<double>(), 0.0);  // the pair squeezes mass out of the gap
  fs::remove_all(out);
}
