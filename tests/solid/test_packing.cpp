// The packing of [[solid.population]]s (solid_fea/packing/, solid_fea/coupled/placement.hpp):
// the same seed gives the same packing bit for bit and another seed another; no two surfaces come
// closer than min_gap, checked here by brute force on the triangle meshes with the test's own
// geometry (not the library's); the volume fraction is the request up to the rounding to a count;
// centres wrap into the periodic box and the gaps hold across its faces (Lees-Edwards faces are
// periodic to the packing: at t = 0 their images are not displaced); walls keep their spacing; an
// impossible request says what fits; the CSV
// list reads and refuses a bad row naming its file and line; two populations pack together.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>

#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/placement.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/mesh/mesh.hpp"
#include "solid_fea/particle/body_frame.hpp"

using namespace lbfea::solid;
namespace proto = lbfea::coupling::protocol;
namespace fs = std::filesystem;

namespace {

// The case of cases/suspension_packing.toml: 12 red cells (D = 24) at 35 % in 54 x 48 x 36,
// Lees-Edwards y faces, x and z periodic.
std::string rbc_case(const std::string& population, const std::string& extra = "") {
  return R"(
[run]
steps = 1
[fluid]
nx = 54
ny = 48
nz = 36
tau = 1.0
y_low = "lees_edwards"
y_high = "lees_edwards"
shear_rate = 2e-4
initial = "shear"
[solid]
[[solid.type]]
name = "rbc"
kind = "shell"
shape = "rbc"
diameter = 24.0
l_fea = 2.0
membrane_shear_modulus = 0.02
bending_stiffness = 0.0044
nu = 0.48
[[solid.population]]
type = "rbc"
)" + population +
         "\n" + extra;
}

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
}

lbfea::coupling::Case load(const std::string& name, const std::string& text) {
  const fs::path file = temp_path(name).string() + ".toml";
  std::ofstream(file) << text;
  auto schema = solid_schema();
  proto::add_coupling_section(schema);
  auto c = lbfea::coupling::Case::load(file, schema);
  fs::remove(file);
  return c;
}

ScenePlacement place(const lbfea::coupling::Case& c) {
  return place_particles(c, proto::flow_scales(c).whole_box());
}

// ---- the test's own geometry: exact triangle distances, written independently of mesh_gap.cpp

using V = Eigen::Vector3d;

double point_segment(const V& p, const V& a, const V& b) {
  const V ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

double point_triangle(const V& p, const V& a, const V& b, const V& c) {
  // Inside the prism over the triangle: the distance to its plane; else to the nearest edge.
  const V n = (b - a).cross(c - a).normalized();
  const V q = p - n * (p - a).dot(n);
  const bool in = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                  (a - c).cross(q - c).dot(n) >= 0;
  if (in) return std::abs((p - a).dot(n));
  return std::min({point_segment(p, a, b), point_segment(p, b, c), point_segment(p, c, a)});
}

double segment_segment(const V& p, const V& q, const V& r, const V& s) {
  // A convex function on [0,1]^2: its minimum is the interior critical point or on the boundary.
  double d = std::min({point_segment(p, r, s), point_segment(q, r, s), point_segment(r, p, q),
                       point_segment(s, p, q)});
  const V u = q - p, v = s - r, w = p - r;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), e = u.dot(w), f = v.dot(w);
  const double den = a * c - b * b;
  if (den > 1e-12 * a * c) {
    const double sc = (b * f - c * e) / den, tc = (a * f - b * e) / den;
    if (sc > 0 && sc < 1 && tc > 0 && tc < 1) d = std::min(d, (w + sc * u - tc * v).norm());
  }
  return d;
}

bool segment_crosses_triangle(const V& p, const V& q, const V& a, const V& b, const V& c) {
  const V n = (b - a).cross(c - a);
  const double dp = (p - a).dot(n), dq = (q - a).dot(n);
  if (dp * dq > 0 || dp == dq) return false;
  const V x = p + (q - p) * (dp / (dp - dq));
  return (b - a).cross(x - a).dot(n) >= 0 && (c - b).cross(x - b).dot(n) >= 0 &&
         (a - c).cross(x - c).dot(n) >= 0;
}

struct Surface {
  Eigen::Matrix3Xd x;
  std::vector<std::array<int, 3>> t;
};

/// Smallest distance between the surfaces, triangle pair by triangle pair; pairs whose bounding
/// boxes are `enough` apart are skipped (their distance is at least that), so the answer is exact
/// below `enough`.
double brute_force_gap(const Surface& A, const Surface& B, double enough) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& ta : A.t) {
    const V a[3] = {A.x.col(ta[0]), A.x.col(ta[1]), A.x.col(ta[2])};
    const V alo = a[0].cwiseMin(a[1]).cwiseMin(a[2]), ahi = a[0].cwiseMax(a[1]).cwiseMax(a[2]);
    for (const auto& tb : B.t) {
      const V b[3] = {B.x.col(tb[0]), B.x.col(tb[1]), B.x.col(tb[2])};
      const V blo = b[0].cwiseMin(b[1]).cwiseMin(b[2]), bhi = b[0].cwiseMax(b[1]).cwiseMax(b[2]);
      const V sep = (blo - ahi).cwiseMax(alo - bhi).cwiseMax(0.0);
      if (sep.norm() >= enough) continue;
      for (int i = 0; i < 3; ++i) {
        if (segment_crosses_triangle(a[i], a[(i + 1) % 3], b[0], b[1], b[2]) ||
            segment_crosses_triangle(b[i], b[(i + 1) % 3], a[0], a[1], a[2]))
          return 0.0;
        best = std::min(
            {best, point_triangle(a[i], b[0], b[1], b[2]), point_triangle(b[i], a[0], a[1], a[2])});
        for (int j = 0; j < 3; ++j)
          best = std::min(best, segment_segment(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
      }
    }
  }
  return best;
}

/// Ray parity along +x: p inside the closed surface.
bool inside(const Surface& s, const V& p) {
  const V far = p + V(1e4, 0.0123, 0.0071);
  int hits = 0;
  for (const auto& t : s.t)
    hits += segment_crosses_triangle(p, far, s.x.col(t[0]), s.x.col(t[1]), s.x.col(t[2]));
  return hits % 2 == 1;
}

/// The scene's surfaces, as the particle system places them.
std::vector<Surface> surfaces(const lbfea::coupling::Case& c, const ScenePlacement& sp) {
  ParticleSystem sys(1, 0.0);
  std::map<std::string, int> ids;
  for (const auto& t : c.tables("solid.type")) {
    const TypeDescription d = build_type(t, c.table("solid"), c.path().parent_path());
    ids[d.name] = d.fe ? sys.add_type(d.fe) : sys.add_type(*d.rigid);
  }
  std::vector<Surface> out;
  for (const auto& p : sp.particles) {
    const long k = sys.add_particle(ids.at(p.type), p.init);
    out.push_back({sys.positions(k), sys.triangles(k)});
  }
  return out;
}

/// The smallest surface gap over every pair and periodic image (x and z periodic; y too between
/// Lees-Edwards faces, whose images are not displaced at t = 0; between y walls no y image).
double smallest_gap(const ScenePlacement& sp, const std::vector<Surface>& s, const double L[3],
                    double enough, long& pairs, bool y_images = true) {
  double worst = std::numeric_limits<double>::infinity();
  pairs = 0;
  const int ky_max = y_images ? 1 : 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i; j < s.size(); ++j)
      for (int kx = -1; kx <= 1; ++kx)
        for (int ky = -ky_max; ky <= ky_max; ++ky)
          for (int kz = -1; kz <= 1; ++kz) {
            if (i == j && kx == 0 && ky == 0 && kz == 0) continue;
            const V shift(kx * L[0], ky * L[1], kz * L[2]);
            Surface b{s[j].x.colwise() + shift, s[j].t};
            const V ci = sp.particles[i].init.position, cj = sp.particles[j].init.position + shift;
            if ((ci - cj).norm() > 2 * 12.3 + 2.0) continue;  // bounding spheres (R0 12 + fit)
            ++pairs;
            worst = std::min(worst, brute_force_gap(s[i], b, enough));
            EXPECT_FALSE(inside(b, ci)) << i << " in " << j;
            EXPECT_FALSE(inside(s[i], cj)) << j << " in " << i;
          }
  return worst;
}

}  // namespace

TEST(Packing, SameSeedSamePackingOtherSeedAnother) {
  // Bitwise: the engines are std::mt19937_64 with our own 53-bit mapping, and the packing uses no
  // libm (packing.hpp), so a rerun reproduces every coordinate exactly.
  const auto a = place(load("pk_a", rbc_case("volume_fraction = 0.35\nseed = 15")));
  const auto b = place(load("pk_b", rbc_case("volume_fraction = 0.35\nseed = 15")));
  const auto o = place(load("pk_o", rbc_case("volume_fraction = 0.35\nseed = 16")));
  ASSERT_EQ(a.particles.size(), 12u);
  ASSERT_EQ(b.particles.size(), a.particles.size());
  ASSERT_EQ(o.particles.size(), a.particles.size());
  double differ = 0.0;
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    EXPECT_EQ(a.particles[i].init.position, b.particles[i].init.position) << i;
    EXPECT_EQ(a.particles[i].init.rotation, b.particles[i].init.rotation) << i;
    differ = std::max(differ, (a.particles[i].init.position - o.particles[i].init.position).norm());
  }
  EXPECT_GT(differ, 1.0);  // another seed: other places (by far more than a lattice spacing)
}

TEST(Packing, NoSurfacesCloserThanTheGapByBruteForce) {
  // Every pair (and every periodic image within reach, y included between Lees-Edwards faces),
  // triangle pair by triangle pair, with the test's own distance code: at least min_gap = 1.5 (the
  // default); no centre inside another surface. Between y walls instead (no y image): every node
  // more than wall_gap = 1.5 from the walls at y = 0 and 48.
  for (const bool walls : {false, true}) {
    std::string text = rbc_case("volume_fraction = 0.35\nseed = 15");
    if (walls) {
      for (const char* key : {"y_low", "y_high"}) {
        const std::string from = std::string(key) + " = \"lees_edwards\"";
        text.replace(text.find(from), from.size(), std::string(key) + " = \"wall\"");
      }
      for (const char* line : {"shear_rate = 2e-4\n", "initial = \"shear\"\n"})
        text.erase(text.find(line), std::string(line).size());
    }
    const auto c = load("pk_gap", text);
    const auto sp = place(c);
    const auto s = surfaces(c, sp);
    const double L[3] = {54, 48, 36};
    long pairs = 0;
    const double worst = smallest_gap(sp, s, L, 1.5, pairs, !walls);
    EXPECT_GT(pairs, 12);
    EXPECT_GE(worst, 1.5) << "closest surfaces" << (walls ? " between walls" : "");
    // The check can fail: a cell against itself moved by 0.5 crosses it (0).
    const Surface moved{s[0].x.colwise() + V(0.5, 0.0, 0.0), s[0].t};
    EXPECT_EQ(brute_force_gap(s[0], moved, 1.5), 0.0);
    double lowest = L[1], highest = 0.0;
    for (const auto& x : s) {
      lowest = std::min(lowest, x.x.row(1).minCoeff());
      highest = std::max(highest, x.x.row(1).maxCoeff());
    }
    if (walls) {
      EXPECT_GE(lowest, 1.5);
      EXPECT_LE(highest, L[1] - 1.5);
    } else {  // the faces are no walls: some cell crosses one
      EXPECT_TRUE(lowest < 0.0 || highest > L[1]) << lowest << " " << highest;
    }
    // The library's own exact measure agrees that nothing is closer (it is reported, not trusted).
    EXPECT_GE(sp.packing["min_surface_gap"].get<double>(), 1.5);
    EXPECT_FALSE(sp.packing["nested"].get<bool>());
  }
}

TEST(Packing, VolumeFractionIsTheRequestUpToTheCount) {
  // The count is the request rounded: |phi - 0.35| <= V / (2 nx ny nz), one cell's share halved
  // (V the meshed volume, 2720 of a 93312 box: 0.0146).
  const auto sp = place(load("pk_phi", rbc_case("volume_fraction = 0.35\nseed = 15")));
  const double V = sp.packing["populations"][0]["meshed_volume"].get<double>();
  const double tol = V / (2.0 * 54 * 48 * 36);
  EXPECT_NEAR(sp.packing["volume_fraction"].get<double>(), 0.35, tol);
  EXPECT_EQ(sp.packing["particles"].get<long>(), 12);
}

TEST(Packing, CentresWrapIntoThePeriodicBox) {
  // x and z are periodic: centres lie in [0, L); some surface crosses a periodic face (so the
  // packing did use the images, whose gaps the brute-force test above checks).
  const auto c = load("pk_wrap", rbc_case("volume_fraction = 0.35\nseed = 15"));
  const auto sp = place(c);
  const auto s = surfaces(c, sp);
  bool crosses = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const V x = sp.particles[i].init.position;
    EXPECT_GE(x.x(), 0.0);
    EXPECT_LT(x.x(), 54.0);
    EXPECT_GE(x.z(), 0.0);
    EXPECT_LT(x.z(), 36.0);
    crosses = crosses || s[i].x.row(0).minCoeff() < 0.0 || s[i].x.row(0).maxCoeff() > 54.0 ||
              s[i].x.row(2).minCoeff() < 0.0 || s[i].x.row(2).maxCoeff() > 36.0;
  }
  EXPECT_TRUE(crosses);
}

TEST(Packing, FlowVelocityIsTheUndisturbedShearAtTheCentre) {
  // velocity = "flow" (the default) with fluid.initial = "shear": u_x = gammadot (y - ny/2), the
  // spin -gammadot/2 about z.
  const auto sp = place(load("pk_flow", rbc_case("volume_fraction = 0.35\nseed = 15")));
  for (const auto& p : sp.particles) {
    EXPECT_DOUBLE_EQ(p.init.velocity.x(), 2e-4 * (p.init.position.y() - 24.0));
    EXPECT_DOUBLE_EQ(p.init.angular_velocity.z(), -1e-4);
  }
}

TEST(Packing, ImpossibleRequestsSayWhatFits) {
  // 40 cells (1.17 of the box's volume: refused before packing); 30 cells (0.87: packed until it
  // jams, then refused with the count it reached); a cell wider than a box of 20.
  auto message = [](const std::string& text) {
    try {
      place(load("pk_bad", text));
    } catch (const lbfea::coupling::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string many = message(rbc_case("count = 40"));
  EXPECT_NE(many.find("solid.population.count = 40"), std::string::npos) << many;
  EXPECT_NE(many.find("than the box holds"), std::string::npos) << many;
  const std::string jam =
      message(rbc_case("count = 30", "[solid.packing]\nmax_sweeps = 4000\nstall_sweeps = 100\n"));
  EXPECT_NE(jam.find("solid.population.count = 30"), std::string::npos) << jam;
  EXPECT_NE(jam.find("what fits is about"), std::string::npos) << jam;
  std::string small = rbc_case("count = 1");
  small.replace(small.find("nx = 54"), 7, "nx = 20");
  small.replace(small.find("nz = 36"), 7, "nz = 20");
  small.replace(small.find("ny = 48"), 7, "ny = 20");
  const std::string big = message(small);
  EXPECT_NE(big.find("does not fit the box"), std::string::npos) << big;
  // A gap a D3Q19 link can span twice, without [contact].
  const std::string close = message(rbc_case("count = 4", "[solid.packing]\nmin_gap = 1.2\n"));
  EXPECT_NE(close.find("solid.packing.min_gap = 1.2 must be above sqrt 2"), std::string::npos)
      << close;
}

TEST(Packing, CsvListReadsAndRefusesBadRowsByFileAndLine) {
  // Rotation columns are [[solid.particle]]'s rotation vector; a bad number names file and line.
  const fs::path csv = temp_path("pk_cells").string() + ".csv";
  std::ofstream(csv) << "type,x,y,z,rx,ry,rz,vx,vy,vz\n"
                        "# a comment\n"
                        "rbc,20,24,18,1.5707963,0,0,0.001,0,0\n";
  std::string text = rbc_case("count = 0");
  const std::string pop = "[[solid.population]]\ntype = \"rbc\"\ncount = 0";
  text.replace(text.find(pop), pop.size(), "");
  text.replace(text.find("[solid]\n"), 8, "[solid]\nparticles_csv = \"" + csv.string() + "\"\n");
  const auto c = load("pk_csv", text);
  const auto list = explicit_particles(c);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].init.rotation, V(1.5707963, 0, 0));
  EXPECT_EQ(list[0].init.velocity, V(0.001, 0, 0));
  EXPECT_EQ(list[0].source, csv.string() + ":3");
  std::ofstream(csv, std::ios::app) << "rbc,20,x24,18,0,0,0,0,0,0\n";
  try {
    explicit_particles(c);
    ADD_FAILURE() << "a bad row was read";
  } catch (const lbfea::coupling::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(csv.string() + ":4: y = \"x24\""), std::string::npos)
        << e.what();
  }
  fs::remove(csv);
}

TEST(Packing, TwoPopulationsPackTogether) {
  // Red cells at 30 % and four platelet-like rigid ellipsoids (semi-axes 3.8, 3.8, 1.1: the
  // paper's 2.5 um x 0.7 um at its scale) in one packing: every surface pair, across the types
  // too, at least min_gap apart by the brute-force check.
  const std::string platelets = R"(
[[solid.type]]
name = "platelet"
kind = "rigid"
shape = "ellipsoid"
semi_axes = [3.8, 3.8, 1.1]
l_fea = 1.5
[[solid.population]]
type = "platelet"
count = 4
seed = 3
)";
  const auto c = load("pk_two", rbc_case("volume_fraction = 0.30\nseed = 15", platelets));
  const auto sp = place(c);
  ASSERT_EQ(sp.particles.size(), 14u);
  EXPECT_EQ(sp.particles.back().type, "platelet");
  const double L[3] = {54, 48, 36};
  long pairs = 0;
  EXPECT_GE(smallest_gap(sp, surfaces(c, sp), L, 1.5, pairs), 1.5);
  EXPECT_GT(pairs, 10);
}
