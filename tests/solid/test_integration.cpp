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
