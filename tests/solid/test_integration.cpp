// Integration tests: lbfea-solid started as a user would, on the verification cases and on
// deliberately bad or unstable input; checks exit status, summary.json and the output files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../common/xdmf_structure.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kSource = LBFEA_SOURCE_DIR;
const fs::path kSolid = fs::path(LBFEA_BINARY_DIR) / "bin" / "lbfea-solid";

fs::path fresh_dir(const std::string& name) {
  fs::path d =
      fs::temp_directory_path() / ("lbfea-solid-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Runs lbfea-solid; returns the exit status, stderr in `err`.
int run(const std::string& args, std::string* err = nullptr) {
  fs::path log = fresh_dir("stderr").string() + ".txt";
  int rc = std::system((kSolid.string() + " --quiet " + args + " 2> " + log.string()).c_str());
  if (err) {
    std::ifstream f(log);
    err->assign(std::istreambuf_iterator<char>(f), {});
  }
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

nlohmann::json summary(const fs::path& out) {
  std::ifstream f(out / "summary.json");
  return nlohmann::json::parse(f);
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

}  // namespace

// Guards: the static inflation case (fit = "volume", l_FEA = 2) runs to status ok and meets the
// issue's 1 % at l_FEA = 2 and at every finer level (measured 0.004 % at 2.008, below 0.014 %
// finer). The first level is the 362-node geodesic sphere: 1.998 inscribed, x 1.0051 volume-fitted
// = 2.008 (the next coarser has 2.4), hence the 2.05 bound. The total error's fitted order is not
// checked: two O(h^2) parts of opposite sign cancel to ~1e-4 (studies.hpp), so it is not in its
// asymptotic range; the FE part against the discrete geometry converges at order ~2 (accepted
// [1.6, 2.4]; measured 1.71, pre-asymptotic), and the virtual-work identity holds to round-off.
TEST(SolidCases, ShellInflationStatic) {
  fs::path out = fresh_dir("inflation");
  ASSERT_EQ(
      run((kSource / "cases/shell_inflation_static.toml").string() + " --out " + out.string()), 0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  const auto& m = s["metrics"];
  EXPECT_LT(m["relative_error"].get<double>(), 0.01);
  EXPECT_LT(m["l_fea"].get<double>(), 2.05);
  ASSERT_GE(m["levels"].size(), 3u);
  for (const auto& level : m["levels"]) {
    if (level["l_fea"].get<double>() <= m["l_fea"].get<double>()) {
      EXPECT_LT(level["relative_error"].get<double>(), 0.01) << level.dump();
    }
    EXPECT_LT(level["virtual_work_error"].get<double>(), 1e-10) << level.dump();
    EXPECT_LT(std::abs(level["volume_deficit"].get<double>()), 1e-12) << level.dump();
  }
  EXPECT_GT(m["discrete_observed_order"].get<double>(), 1.6);
  EXPECT_LT(m["discrete_observed_order"].get<double>(), 2.4);
  EXPECT_TRUE(fs::exists(out / "surfaces.xmf"));
  EXPECT_TRUE(fs::exists(out / "surfaces_00000000.h5"));
  fs::remove_all(out);
}

// Guards: the same case on the inscribed mesh (fit = "nodes") converges at order ~2 (flat facets:
// volume and area deficits O(h^2); accepted [1.6, 2.4]), and reports the inscribed mesh's volume
// deficit: positive, below the 3 % of Mesh.SphereIsClosedOutwardAndSized (1.5 % at l_FEA = 2).
TEST(SolidCases, ShellInflationStaticInscribed) {
  fs::path out = fresh_dir("inflation-nodes");
  ASSERT_EQ(run((kSource / "cases/shell_inflation_static.toml").string() +
                " --set 'solid.type.fit=\"nodes\"' --out " + out.string()),
            0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  const auto& m = s["metrics"];
  EXPECT_GT(m["observed_order"].get<double>(), 1.6);
  EXPECT_LT(m["observed_order"].get<double>(), 2.4);
  EXPECT_GT(m["volume_deficit"].get<double>(), 0.0);
  EXPECT_LT(m["volume_deficit"].get<double>(), 0.03);
  fs::remove_all(out);
}

// Guards: the plate case meets 2 % of Kirchhoff theory and converges (order accepted [1.6, 2.6]).
TEST(SolidCases, PlateBending) {
  fs::path out = fresh_dir("plate");
  ASSERT_EQ(run((kSource / "cases/plate_bending.toml").string() + " --out " + out.string()), 0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_LT(s["metrics"]["relative_error"].get<double>(), 0.02);
  EXPECT_GT(s["metrics"]["observed_order"].get<double>(), 1.6);
  EXPECT_LT(s["metrics"]["observed_order"].get<double>(), 2.6);
  fs::remove_all(out);
}

// Guards: the breathing case (a copy coarsened to l_FEA = 3 to keep CI fast) gives the period
// within 2 % from both the modal analysis and the transient run.
TEST(SolidCases, ShellBreathing) {
  fs::path out = fresh_dir("breathing");
  std::ifstream in(kSource / "cases/shell_breathing.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto replace = [&](const std::string& a, const std::string& b) {
    auto at = text.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    text.replace(at, a.size(), b);
  };
  replace("l_fea = 2.0", "l_fea = 3.0");
  replace("refine_l_fea = [4.0, 3.0]", "refine_l_fea = []");
  write(out.string() + "-case/shell_breathing.toml", text);
  ASSERT_EQ(run(out.string() + "-case/shell_breathing.toml --out " + out.string()), 0);
  fs::remove_all(out.string() + "-case");
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_LT(s["metrics"]["relative_error_modal"].get<double>(), 0.02);
  EXPECT_LT(s["metrics"]["relative_error_transient"].get<double>(), 0.02);
  fs::remove_all(out);
}

// Guards: a transient run writes the XDMF series and one HDF5 file per output step, and, as the
// case file states, each free particle keeps its linear and angular momentum and its centre's
// uniform motion. The pressure pulse has no net force or torque on a closed surface (sum of the
// triangles' area vectors and of centroid x area vector vanish for a closed polyhedron, so the
// nodal load's net force and torque are round-off), and ParticleSystem integrates P and L as its
// state (P += h F, L += h T): the changes relative to m u_max and m u_max a (summary's
// momentum_change_meaning) can only be round-off, bound 1e-10 (1e-16 per operation, a few hundred
// steps, the reconstruction of P and L from the node velocities each time). 100 steps reach t = 50,
// inside the pulse (0 .. 60), so the load is on. Would fail if a load leaked momentum (a net force
// from a wrong sign of a triangle's normal, a torque taken about the wrong point), if the
// frame's fictitious loads had a net part, or if the summary reported momenta from the wrong frame.
TEST(SolidCases, TransientRbcPulse) {
  fs::path out = fresh_dir("rbc");
  ASSERT_EQ(
      run((kSource / "cases/solid_rbc_pulse.toml").string() + " --steps 100 --out " + out.string()),
      0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  EXPECT_TRUE(fs::exists(out / "surfaces_00000050.h5"));
  EXPECT_TRUE(fs::exists(out / "surfaces_00000100.h5"));
  std::ifstream x(out / "surfaces.xmf");
  std::string xmf((std::istreambuf_iterator<char>(x)), {});
  EXPECT_NE(xmf.find("TopologyType=\"Triangle\""), std::string::npos);
  // One Uniform grid per output step, nothing nested (issue 17).
  const auto st = lbfea::test::scan_xdmf(xmf);
  EXPECT_TRUE(st.ok()) << st.error;
  ASSERT_EQ(st.steps.size(), 3u);  // steps 0, 50, 100
  EXPECT_EQ(st.steps.back().attributes,
            (std::vector<std::string>{"velocities", "forces", "particle"}));
  EXPECT_EQ(st.steps.back().hdf_paths.front(), "surfaces_00000100.h5:/triangles");
  const auto& m = s["metrics"];
  std::printf(
      "rbc pulse: linear_momentum_change %.3g, angular_momentum_change %.3g, centre_drift %.3g, "
      "net_force_over_load %.3g\n",
      m["linear_momentum_change"].get<double>(), m["angular_momentum_change"].get<double>(),
      m["centre_drift"].get<double>(), m["net_force_over_load"].get<double>());
  EXPECT_LT(m["net_force_over_load"].get<double>(), 1e-12);  // the pulse was on, self-equilibrated
  EXPECT_LT(m["linear_momentum_change"].get<double>(), 1e-10);
  EXPECT_LT(m["angular_momentum_change"].get<double>(), 1e-10);
  EXPECT_LT(m["centre_drift"].get<double>(), 1e-10);
  ASSERT_EQ(m["particles"].size(), 3u);
  for (const auto& p : m["particles"]) {
    // The per-particle values against their start values, component by component.
    const double ps = p["momentum_scale"].get<double>(),
                 ls = p["angular_momentum_scale"].get<double>();
    ASSERT_GT(ps, 0.0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p["linear_momentum"][k].get<double>(),
                  p["linear_momentum_start"][k].get<double>(), 1e-10 * ps);
      EXPECT_NEAR(p["angular_momentum"][k].get<double>(),
                  p["angular_momentum_start"][k].get<double>(), 1e-10 * ls);
    }
  }
  // The start values are the case's: particle 0, an RBC of mass m at (0.01, 0, 0); particle 2, the
  // rigid ball, at (0, -0.01, 0) with L = r x m v + I w about the lab origin.
  const auto& p0 = m["particles"][0]["linear_momentum_start"];
  EXPECT_GT(p0[0].get<double>(), 0.0);
  EXPECT_LT(std::abs(p0[1].get<double>()) + std::abs(p0[2].get<double>()),
            1e-12 * p0[0].get<double>());
  const auto& p2 = m["particles"][2]["linear_momentum_start"];
  EXPECT_LT(p2[1].get<double>(), 0.0);
  // The RBCs wobbled: the pulse strained them.
  EXPECT_GT(m["particles"][0]["strain_energy"].get<double>(), 0.0);
  fs::remove_all(out);
}

// Guards: bad input exits 2 with a message naming the file, line, key and what is allowed.
TEST(SolidCases, BadPoissonRatioIsAnInputError) {
  fs::path dir = fresh_dir("bad");
  write(dir / "bad.toml",
        "[run]\nsteps = 1\n[solid]\n[[solid.type]]\nname = \"s\"\nnu = 0.6\n"
        "[[solid.particle]]\ntype = \"s\"\n");
  std::string err;
  EXPECT_EQ(run((dir / "bad.toml").string() + " --out " + (dir / "out").string(), &err), 2);
  EXPECT_NE(err.find("bad.toml:6"), std::string::npos) << err;
  EXPECT_NE(err.find("nu"), std::string::npos) << err;
  fs::remove_all(dir);
}

// Guards: the corotated elements exist for shells only; on a solid type the key is an input error
// naming the line, not a silently ignored option.
TEST(SolidCases, CorotationalSolidTypeIsAnInputError) {
  fs::path dir = fresh_dir("corot");
  write(dir / "c.toml",
        "[run]\nsteps = 1\n[solid]\n[[solid.type]]\nname = \"s\"\nkind = \"solid\"\n"
        "corotational = true\n[[solid.particle]]\ntype = \"s\"\n");
  std::string err;
  EXPECT_EQ(run((dir / "c.toml").string() + " --out " + (dir / "out").string(), &err), 2);
  EXPECT_NE(err.find("c.toml:7"), std::string::npos) << err;
  EXPECT_NE(err.find("shell types only"), std::string::npos) << err;
  fs::remove_all(dir);
}

// Guards: a particle naming no type is refused before the run (exit 2, the known types listed).
TEST(SolidCases, UnknownParticleTypeIsAnInputError) {
  fs::path dir = fresh_dir("unknown");
  write(dir / "u.toml",
        "[run]\nsteps = 1\n[solid]\n[[solid.type]]\nname = \"s\"\n[[solid.particle]]\ntype = "
        "\"t\"\n");
  std::string err;
  EXPECT_EQ(run((dir / "u.toml").string() + " --out " + (dir / "out").string(), &err), 2);
  EXPECT_NE(err.find("known: s"), std::string::npos) << err;
  fs::remove_all(dir);
}

// Guards: beta = 1/6 above its stability limit is warned about and the blow-up is a diagnosed
// stop (exit 3, status unstable), not a silent NaN. dt = 0.5 is ~4x the limit of this tet ball.
TEST(SolidCases, UnstableNewmarkIsDiagnosed) {
  fs::path dir = fresh_dir("unstable");
  write(dir / "u.toml",
        "[run]\nsteps = 400\n[solid]\ndt = 0.5\nnewmark_beta = 0.1666666667\n"
        "[[solid.type]]\nname = \"ball\"\nkind = \"solid\"\nradius = 3.0\nl_fea = 1.5\nE = 100.0\n"
        "[[solid.particle]]\ntype = \"ball\"\n[solid.load]\nnodal_force_nodes = [0]\nnodal_force = "
        "[0.01, 0.0, 0.0]\n");
  std::string err;
  EXPECT_EQ(run((dir / "u.toml").string() + " --out " + (dir / "out").string(), &err), 3);
  EXPECT_NE(err.find("stability limit"), std::string::npos) << err;
  EXPECT_EQ(summary(dir / "out")["status"], "unstable");
  fs::remove_all(dir);
}

// Guards the packing's refusals through the executable (issue 15): the suspension case asking for
// 40 cells (1.17 of the box volume) and a particles_csv row that is not a number both exit 2
// before anything runs, naming the key and what fits, or the file and line.
TEST(SolidCases, ImpossiblePackingAndBadCsvRowExitTwo) {
  fs::path dir = fresh_dir("packing");
  std::string err;
  const std::string c = (kSource / "cases/suspension_packing.toml").string();
  EXPECT_EQ(run(c + " --check --set solid.population.count=40 --set "
                    "solid.population.volume_fraction=0",
                &err),
            2);
  EXPECT_NE(err.find("than the box holds"), std::string::npos) << err;
  EXPECT_EQ(run(c + " --check --set solid.population.volume_fraction=0.6", &err), 2);
  EXPECT_NE(err.find("what fits is about"), std::string::npos) << err;
  write(dir / "cells.csv", "type,x,y,z,rx,ry,rz\nrbc,20,24,18,0,0,0\nrbc,40,2q,18,0,0,0\n");
  std::ifstream in(c);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("[[solid.population]]"), std::string::npos, "");
  text.replace(text.find("[solid]\n"), 8, "[solid]\nparticles_csv = \"cells.csv\"\n");
  write(dir / "csv.toml", text);
  EXPECT_EQ(run((dir / "csv.toml").string() + " --check", &err), 2);
  EXPECT_NE(err.find("cells.csv:3: y = \"2q\""), std::string::npos) << err;
  fs::remove_all(dir);
}

namespace {

// lbfea-solid on cases/cantilever_tip_load.toml with --set overrides; the summary's metrics.
nlohmann::json cantilever(const std::string& name, const std::string& sets) {
  fs::path out = fresh_dir(name);
  EXPECT_EQ(
      run((kSource / "cases/cantilever_tip_load.toml").string() + " --out " + out.string() + sets),
      0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  fs::remove_all(out);
  return s["metrics"];
}

double tip_w(const nlohmann::json& m) {
  return m["groups"]["tip"]["mean_displacement"][2].get<double>();
}

std::string mesh_set(const std::string& mesh) {
  return " --set 'solid.type[0].gmsh_file=\"meshes/cantilever_" + mesh + ".msh\"'";
}

}  // namespace

// Guards: the MacNeal-Harder straight cantilever (MacNeal & Harder 1985, FEAD 1, 3-20; length 6,
// width 0.2, thickness 0.1, E = 1e7, unit tip load, clamped root) from Gmsh groups. Reference
// P L^3 / (3 E I) = 0.432 (Euler-Bernoulli; their table: 0.4321).
//  * nu = 0: plate and beam theory coincide, so 0.432 is the exact limit; the DKT error is
//    O(h^2): measured -2.0e-3, -5.3e-4, -1.3e-4 on 6x1, 12x2, 24x4; the fitted order is
//    accepted in [1.8, 2.2] and the finest within 0.05 %.
//  * nu = 0.3 (the benchmark as published): the clamped root also holds the anticlastic
//    curvature a beam ignores, and the corner singularity slows convergence to order ~1:
//    measured -2.3 %, -1.2 %, -0.65 %; accepted within 3 % on 6x1 (the band MacNeal and Harder
//    grade as passing) and 1 % on 24x4, each finer mesh closer.
//  * equilibrium: the root's reaction balances the unit load to the solve's round-off (1e-6).
TEST(SolidCases, CantileverTipLoadMatchesBeamTheory) {
  const double ref = 0.432;
  std::vector<double> h{1.0, 0.5, 0.25}, e0, e3;
  for (const char* mesh : {"6x1", "12x2", "24x4"}) {
    auto m0 =
        cantilever(std::string("cant0-") + mesh, mesh_set(mesh) + " --set 'solid.type[0].nu=0.0'");
    auto m3 = cantilever(std::string("cant3-") + mesh, mesh_set(mesh));
    e0.push_back(std::abs(tip_w(m0) - ref) / ref);
    e3.push_back((tip_w(m3) - ref) / ref);
    EXPECT_NEAR(m3["reaction_force"][2].get<double>(), -1.0, 1e-6);
    EXPECT_NEAR(m3["groups"]["root"]["reaction"][2].get<double>(), -1.0, 1e-6);
    EXPECT_EQ(m3["groups"]["root"]["mean_displacement"][2].get<double>(), 0.0);
  }
  const double order = std::log(e0[0] / e0[2]) / std::log(h[0] / h[2]);
  EXPECT_GT(order, 1.8);
  EXPECT_LT(order, 2.2);
  EXPECT_LT(e0[2], 5e-4);
  EXPECT_LT(std::abs(e3[0]), 0.03);
  EXPECT_LT(std::abs(e3[2]), 0.01);
  EXPECT_LT(std::abs(e3[1]), std::abs(e3[0]));
  EXPECT_LT(std::abs(e3[2]), std::abs(e3[1]));
}

namespace {
// The cantilever case as a transient run: Newmark (beta 1/4) at dt = 0.01, about T_1 / 70 for
// the first bending mode (T_1 = 2 pi / (3.516 sqrt(E I / (rho b t L^4))) = 0.705).
std::string kTransient =
    " --set solid.analysis='\"transient\"' --set solid.dt=0.01 --set run.steps=";
}  // namespace

// Guards: supports and group loads in a transient run. A unit tip force applied at t = 0 to the
// cantilever at rest: undamped, the tip swings between 0 and twice the static deflection (one
// dominant mode; measured peak 1.998 x static, midpoint -0.1 %), accepted within 2 % over 15 s
// (21 periods); with Rayleigh damping 1 at omega_1 = 8.9 and at 89 it settles on the static
// deflection (5 s: e^{-44} of the start; measured 4e-9 relative, accepted 1e-6).
TEST(SolidCases, CantileverStepLoadOscillatesAboutTheStaticDeflection) {
  const double w_static = tip_w(cantilever("cant-static", ""));
  fs::path out = fresh_dir("cant-step");
  ASSERT_EQ(run((kSource / "cases/cantilever_tip_load.toml").string() + " --out " + out.string() +
                kTransient + "1500"),
            0);
  auto s = summary(out);
  EXPECT_EQ(s["status"], "ok");
  const auto& tip = s["metrics"]["groups"]["tip"];
  const double lo = tip["mean_displacement_min"][2].get<double>();
  const double hi = tip["mean_displacement_max"][2].get<double>();
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi / w_static, 2.0, 0.02);
  EXPECT_NEAR(0.5 * (lo + hi) / w_static, 1.0, 0.02);
  EXPECT_TRUE(fs::exists(out / "groups.csv"));
  fs::remove_all(out);

  auto damped =
      cantilever("cant-damped", kTransient +
                                    "500 --set 'solid.type[0].damping_ratios=[1.0, 1.0]' --set "
                                    "'solid.type[0].damping_frequencies=[8.9, 89.0]'");
  EXPECT_NEAR(tip_w(damped) / w_static, 1.0, 1e-6);
}

namespace {

// A one-tetrahedron solid whose faces form the surface group "face" and whose apex is the point
// group "apex".
const char* kTetGroups = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
0 1 "apex"
2 2 "face"
3 3 "body"
$EndPhysicalNames
$Entities
1 0 1 1
1 0 0 1 1 1
1 0 0 0 1 1 0 1 2 0
1 0 0 0 1 1 1 1 3 0
$EndEntities
$Nodes
1 4 1 4
3 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
3 3 1 3
0 1 15 1
1 4
2 1 2 1
2 1 3 2
3 1 4 1
3 1 2 3 4
$EndElements
)";

// Runs the cantilever case with `extra` appended to a copy of it; returns the exit status and
// stderr.
int bad_cantilever(const std::string& name, const std::string& replace_from,
                   const std::string& extra, std::string& err, const std::string& sets = "") {
  fs::path dir = fresh_dir(name);
  std::ifstream in(kSource / "cases/cantilever_tip_load.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  if (!replace_from.empty()) text = text.substr(0, text.find(replace_from));
  text += extra;
  const std::string mesh = (kSource / "cases/meshes/cantilever_12x2.msh").string();
  text.replace(text.find("meshes/cantilever_12x2.msh"), 26, mesh);
  write(dir / "c.toml", text);
  const int rc = run((dir / "c.toml").string() + " --out " + (dir / "out").string() + sets, &err);
  fs::remove_all(dir);
  return rc;
}

}  // namespace

// Guards: the resolved case of a group run (every default written, supports = "minimal" and zero
// tractions included) means the same: the gmsh type's resolved fit key aside (an older rule of
// solid.type.fit for gmsh meshes rejects it; dropped here), it reruns to the same tip deflection.
TEST(SolidCases, CantileverResolvedCaseReruns) {
  fs::path out = fresh_dir("cant-resolved");
  ASSERT_EQ(run((kSource / "cases/cantilever_tip_load.toml").string() + " --out " + out.string()),
            0);
  std::ifstream in(out / "case.resolved.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto fit = text.find("\nfit = ");
  ASSERT_NE(fit, std::string::npos);
  text.erase(fit + 1, text.find('\n', fit + 1) - fit);
  text.replace(text.find("meshes/cantilever_12x2.msh"), 26,
               (kSource / "cases/meshes/cantilever_12x2.msh").string());
  write(out / "again.toml", text);
  std::string err;
  ASSERT_EQ(run((out / "again.toml").string() + " --out " + (out / "again").string(), &err), 0)
      << err;
  EXPECT_EQ(tip_w(summary(out)["metrics"]), tip_w(summary(out / "again")["metrics"]));
  fs::remove_all(out);
}

// Guards: each misuse of the group keys is an input error (exit 2) naming the file, line and
// key, and where a group is wrong, the groups the mesh has.
TEST(SolidCases, GroupConditionErrorsExitTwo) {
  std::string err;
  // An unknown group: the mesh's groups are listed.
  EXPECT_EQ(bad_cantilever("g-unknown", "",
                           "[[solid.support]]\ngroup = \"rooot\"\nfix = [\"ux\"]\n", err),
            2);
  EXPECT_NE(err.find("c.toml:"), std::string::npos) << err;
  EXPECT_NE(err.find("solid.support.group"), std::string::npos) << err;
  EXPECT_NE(err.find("root (line, 3 nodes)"), std::string::npos) << err;
  EXPECT_NE(err.find("tip_corner (point, 1 node)"), std::string::npos) << err;
  // A traction on a line group.
  EXPECT_EQ(bad_cantilever("g-kind", "",
                           "[[solid.load.group]]\ngroup = \"tip\"\ntraction = [0, 0, 1]\n", err),
            2);
  EXPECT_NE(err.find("solid.load.group.traction"), std::string::npos) << err;
  EXPECT_NE(err.find("needs a surface group"), std::string::npos) << err;
  // An unknown component.
  EXPECT_EQ(
      bad_cantilever("g-comp", "", "[[solid.support]]\ngroup = \"tip\"\nfix = [\"uw\"]\n", err), 2);
  EXPECT_NE(err.find("solid.support.fix"), std::string::npos) << err;
  // solid.supports (other than its default, "minimal", which the groups replace) as well as
  // [[solid.support]].
  EXPECT_EQ(
      bad_cantilever("g-both", "", "", err, " --set solid.supports='\"simply_supported_edges\"'"),
      2);
  EXPECT_NE(err.find("solid.supports"), std::string::npos) << err;
  EXPECT_NE(err.find("together with [[solid.support]]"), std::string::npos) << err;
  // Supports that leave rigid motion in a static run: the root's translations only leave the
  // turn about the root edge (the y axis through x = 0).
  EXPECT_EQ(bad_cantilever("g-rigid", "[[solid.support]]",
                           "[[solid.support]]\ngroup = \"root\"\nfix = [\"ux\", \"uy\", \"uz\"]\n"
                           "[[solid.load.group]]\ngroup = \"tip\"\nforce = [0, 0, 1]\n",
                           err),
            2);
  EXPECT_NE(err.find("1 rigid motion(s) free"), std::string::npos) << err;
  EXPECT_NE(err.find("rotation about the axis (0, "), std::string::npos) << err;
  // A prescribed value on a component that is not held.
  EXPECT_EQ(bad_cantilever("g-value", "[[solid.support]]",
                           "[[solid.support]]\ngroup = \"root\"\nfix = [\"ux\", \"uy\", \"uz\", "
                           "\"rx\", \"ry\"]\nrotation = [0, 0, 0.1]\n",
                           err),
            2);
  EXPECT_NE(err.find("solid.support.rotation"), std::string::npos) << err;
  EXPECT_NE(err.find("add \"rz\""), std::string::npos) << err;

  // A rotation held on a tetrahedral mesh; a traction on its point group.
  fs::path dir = fresh_dir("g-tet");
  write(dir / "tet.msh", kTetGroups);
  const std::string head =
      "[run]\nsteps = 0\n[solid]\nanalysis = \"static\"\n[[solid.type]]\nname = \"t\"\n"
      "kind = \"solid\"\nshape = \"gmsh\"\ngmsh_file = \"tet.msh\"\n";
  write(dir / "rot.toml", head + "[[solid.support]]\ngroup = \"face\"\nfix = [\"ux\", \"rx\"]\n");
  EXPECT_EQ(run((dir / "rot.toml").string() + " --out " + (dir / "o1").string(), &err), 2);
  EXPECT_NE(err.find("rot.toml:12"), std::string::npos) << err;
  EXPECT_NE(err.find("no rotational DOFs"), std::string::npos) << err;
  write(dir / "pt.toml", head + "[[solid.load.group]]\ngroup = \"apex\"\npressure = 1.0\n");
  EXPECT_EQ(run((dir / "pt.toml").string() + " --out " + (dir / "o2").string(), &err), 2);
  EXPECT_NE(err.find("apex is a point group"), std::string::npos) << err;
  // The same tet clamped on its face and pulled at the apex by a total force: runs, and the
  // face's reaction balances it.
  write(dir / "ok.toml", head +
                             "[[solid.support]]\ngroup = \"face\"\nfix = [\"ux\", \"uy\", \"uz\"]\n"
                             "[[solid.load.group]]\ngroup = \"apex\"\nforce = [0, 0, 0.01]\n");
  ASSERT_EQ(run((dir / "ok.toml").string() + " --out " + (dir / "o3").string(), &err), 0) << err;
  auto s = summary(dir / "o3");
  EXPECT_NEAR(s["metrics"]["groups"]["face"]["reaction"][2].get<double>(), -0.01, 1e-12);
  EXPECT_GT(s["metrics"]["groups"]["apex"]["mean_displacement"][2].get<double>(), 0.0);
  fs::remove_all(dir);
}
