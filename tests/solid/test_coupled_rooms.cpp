// The coupled solid's rooms on their own (solid_fea/coupled/): loads (gravity less buoyancy at the
// centre of volume, refusal of non-finite tractions), the stresslet's velocity term for membranes,
// the spin fit, the stability advice's mass limit, the verification table and the coupled case's
// checks (placement, spreading with nodal traffic, the solid's dt).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "coupling_protocol/errors/errors.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/coupled_case.hpp"
#include "solid_fea/coupled/loads.hpp"
#include "solid_fea/coupled/particle_diagnostics.hpp"
#include "solid_fea/coupled/stability_advice.hpp"
#include "solid_fea/coupled/verification.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/particle/surface_diagnostics.hpp"

using namespace lbfea::solid;
namespace proto = lbfea::coupling::protocol;

namespace {

/// A sphere whose upper half is refined by splitting each triangle at its centroid (1 to 3): the
/// surface and its volume are unchanged, but the node centroid moves well above the volume centroid
/// (what a Gmsh mesh refined on one side looks like).
SurfaceMesh lopsided_sphere(double r) {
  SurfaceMesh m = sphere_surface(r, 2.0);
  std::vector<std::array<int, 3>> tris;
  for (const auto& t : m.triangles) {
    const Vec3 c = (m.nodes[t[0]] + m.nodes[t[1]] + m.nodes[t[2]]) / 3.0;
    if (c.z() <= 0) {
      tris.push_back(t);
      continue;
    }
    const int k = int(m.nodes.size());
    m.nodes.push_back(c);
    tris.push_back({t[0], t[1], k});
    tris.push_back({t[1], t[2], k});
    tris.push_back({t[2], t[0], k});
  }
  m.triangles = tris;
  return m;
}

Eigen::Matrix3Xd as_matrix(const std::vector<Vec3>& nodes) {
  Eigen::Matrix3Xd x(3, long(nodes.size()));
  for (std::size_t i = 0; i < nodes.size(); ++i) x.col(long(i)) = nodes[i];
  return x;
}

/// A scene of one rigid particle of the given surface, density 2, placed at `at`.
CoupledScene rigid_scene(const SurfaceMesh& m, const Vec3& at) {
  CoupledScene s{{}, ParticleSystem(1, 1.0), {}, {}, {}};
  TypeDescription d;
  d.name = "rigid";
  d.kind = TypeKind::Rigid;
  d.rigid = std::make_shared<RigidParticleType>(RigidParticleType::solid_of("rigid", m, 2.0));
  s.types.push_back(d);
  const int type = s.system.add_type(*d.rigid);
  s.system.add_particle(type, {at, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  Body b;
  b.type = type;
  b.displaces_fluid = true;
  for (const auto& t : s.system.triangles(0))
    for (int v : t) b.triangles.push_back(v);
  const Eigen::Matrix3Xd x = s.system.positions(0);
  b.volume0 = measure_surface({x.data(), std::size_t(x.size())}, b.triangles).volume;
  s.bodies.push_back(b);
  s.table.add_particle(0, std::uint32_t(x.cols()), std::uint32_t(b.triangles.size() / 3));
  return s;
}

}  // namespace

TEST(CoupledLoads, CentredWeightsActAtTheCentreWithNoMoment) {
  // Guards centred_weights: sum 1 and zero first moment about c (round-off: 1e-12 of the radius).
  const Eigen::Matrix3Xd x = as_matrix(lopsided_sphere(5.0).nodes);
  const Vec3 c(0.1, -0.2, 0.3);
  const std::vector<double> w = centred_weights(x, c);
  double sum = 0;
  Vec3 moment = Vec3::Zero();
  for (long i = 0; i < x.cols(); ++i) {
    sum += w[std::size_t(i)];
    moment += w[std::size_t(i)] * (x.col(i) - c);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_LT(moment.norm(), 1e-12 * 5.0);
}

TEST(CoupledLoads, RigidBuoyancyHasNoTorqueOnALopsidedMesh) {
  // Guards the defect: gravity less buoyancy was split equally over the surface nodes, a torque
  // (node centroid - volume centroid) x F on any mesh whose node centroid is not its volume
  // centroid. The load must be (m - V) g with no torque about the centre (round-off, 1e-12 |F| R).
  const double R = 5.0;
  const SurfaceMesh m = lopsided_sphere(R);
  CoupledScene scene = rigid_scene(m, Vec3(20, 20, 20));
  const Vec3 g(1e-5, 0.0, -2e-5);
  Loads loads(scene, {proto::Spreading::Linear, 1.0, g});
  loads.take(proto::TractionView{}, 0, scene.positions());
  const Eigen::Matrix3Xd x = scene.system.positions(0);
  const Eigen::Matrix3Xd& f = loads.forces()[0].force;
  const Vec3 c = scene.system.pose(0).centre;
  Vec3 F = Vec3::Zero(), T = Vec3::Zero();
  for (long i = 0; i < x.cols(); ++i) {
    F += f.col(i);
    T += (x.col(i) - c).cross(Vec3(f.col(i)));
  }
  const Vec3 want = (scene.mass(0) - scene.bodies[0].volume0) * g;
  EXPECT_LT((F - want).norm(), 1e-12 * want.norm());
  EXPECT_LT(T.norm(), 1e-12 * want.norm() * R);
  // Not vacuous: equal shares would turn this mesh (its node centroid sits well above c).
  const Vec3 node_centroid = x.rowwise().mean();
  EXPECT_GT((node_centroid - c).cross(want).norm(), 1e-3 * want.norm() * R);
}

TEST(CoupledLoads, NonFiniteTractionsStopNamingTheParticle) {
  // Guards: a NaN link force from the fluid is a diagnosed stop before it reaches any state.
  CoupledScene scene = rigid_scene(sphere_surface(4.0, 2.0), Vec3(10, 10, 10));
  Loads loads(scene, {});
  proto::Link bad{};
  bad.particle = 0;
  bad.force[1] = std::numeric_limits<double>::quiet_NaN();
  proto::TractionView tv;
  tv.links = std::span<const proto::Link>(&bad, 1);
  try {
    loads.take(tv, 40, scene.positions());
    FAIL() << "a NaN traction must stop the run";
  } catch (const lbfea::coupling::NumericalInstability& e) {
    EXPECT_EQ(e.check(), "non-finite tractions");
    EXPECT_EQ(e.where(), "particle 0");
    EXPECT_EQ(e.step(), 40);
  }
}

TEST(CoupledDiagnostics, MembraneStressletCountsTheInteriorViscosity) {
  // Guards the defect: the link sum of a membrane is the net traction of both sides, so the
  // stresslet's velocity term is -(mu - mu_in) int (u n + n u) dA. A force-free membrane moving
  // with a pure strain u = E x (a material surface) has, for a sphere of volume V,
  // int (u n + n u) dA = 2 V E (divergence theorem): the old coefficient -mu gave S = -2 mu V E
  // where the answer with mu_in = mu is 0, and with the paper's mu_in = 5 mu it is +8 mu V E.
  const SurfaceMesh m = sphere_surface(6.0, 1.5);
  std::vector<double> xyz, vel;
  std::vector<std::int32_t> tri;
  const double E12 = 1e-3;  // E = E12 (e1 e2 + e2 e1)
  for (const Vec3& p : m.nodes) {
    xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
    vel.insert(vel.end(), {E12 * p.y(), E12 * p.x(), 0.0});
  }
  for (const auto& t : m.triangles) tri.insert(tri.end(), {t[0], t[1], t[2]});
  const double V = measure_surface(xyz, tri).volume, mu = 0.1;
  Body membrane;
  membrane.membrane = true;
  Body solid;
  auto S12 = [&](const Body& b, double mu_in) {
    return stresslet({}, {}, Vec3::Zero(), xyz, tri, vel,
                     stresslet_velocity_coefficient(b, {mu, mu_in}))(0, 1);
  };
  // The polyhedron's surface integral of a linear field is exact: round-off against mu V E12 ~
  // 2e-5.
  EXPECT_NEAR(S12(membrane, mu), 0.0, 1e-15);
  EXPECT_NEAR(S12(membrane, 5 * mu), 8 * mu * V * E12, 1e-12 * mu * V * E12);
  EXPECT_NEAR(S12(solid, 0.0), -2 * mu * V * E12, 1e-12 * mu * V * E12);
}

TEST(CoupledDiagnostics, NearContactForcesEnterTheStresslet) {
  // Guards the bulk stress of lubricated gaps: a near-contact force pair applied at two opposite
  // nodes of a rigid sphere at rest (no fluid load) is a force dipole, and the stresslet must hold
  // its first moment, S = sum 1/2 ((x - c) F + F (x - c)), trace-free as the stresslet is; before
  // the fix it held only the links' forces and gave 0. Exact: the sum is the formula's own
  // (round-off, 1e-15 of |x F|).
  const SurfaceMesh m = sphere_surface(5.0, 2.0);
  CoupledScene scene = rigid_scene(m, Vec3(20, 20, 20));
  Loads loads(scene, {proto::Spreading::Linear, 1.0, Vec3::Zero()});
  loads.take(proto::TractionView{}, 0, scene.positions());
  ParticleDiagnostics diag(scene, {0.1, 0.1});
  const Eigen::Matrix3Xd x = scene.system.positions(0);
  NodalForces contact{Eigen::Matrix3Xd::Zero(3, x.cols()), Eigen::Matrix3Xd()};
  const Vec3 F(1e-3, 2e-3, 0.0);
  contact.force.col(0) = F;
  contact.force.col(1) = -F;
  const ParticleRow without = diag.record(0, scene.positions(), loads)[0];
  const ParticleRow with = diag.record(1, scene.positions(), loads, {contact})[0];
  const Vec3 c = with.centre;
  const Eigen::Matrix3d xf =
      (Vec3(x.col(0)) - c) * F.transpose() - (Vec3(x.col(1)) - c) * F.transpose();
  Eigen::Matrix3d want = 0.5 * (xf + xf.transpose());
  want -= want.trace() / 3.0 * Eigen::Matrix3d::Identity();
  EXPECT_EQ(without.stresslet.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((with.stresslet - want).cwiseAbs().maxCoeff(), 1e-15 * 10.0 * F.norm());
  EXPECT_GT(want.cwiseAbs().maxCoeff(), 1e-3 * F.norm());  // not vacuous: the dipole has a moment
}

TEST(CoupledDiagnostics, SpinFitIsExactForRigidRotation) {
  // Guards fitted_spin: v = V + w x (x - c) is recovered to round-off.
  const Eigen::Matrix3Xd x = as_matrix(sphere_surface(5.0, 2.0).nodes);
  const Vec3 c(1, 2, 3), V(0.01, 0, -0.02), w(0.001, -0.002, 0.003);
  Eigen::Matrix3Xd xs = x.colwise() + c, v(3, x.cols());
  for (long i = 0; i < x.cols(); ++i) v.col(i) = V + w.cross(Vec3(x.col(i)));
  EXPECT_LT((fitted_spin(xs, v, c, V) - w).norm(), 1e-15);
}

TEST(StabilityAdvice, MembraneMassLimitScalesWithTheMeshSquared) {
  // Guards the advice's rule rho t >= 2 (2 / l_FEA)^2 (README "Coupling stability": the capsule at
  // l_FEA = 2 fails at 1.5 and runs at 2; the inflated sphere at l_FEA = 1.5 runs at 6, grows at
  // 3).
  EXPECT_DOUBLE_EQ(membrane_areal_mass_limit(2.0), 2.0);
  EXPECT_DOUBLE_EQ(membrane_areal_mass_limit(1.0), 8.0);
  EXPECT_GT(membrane_areal_mass_limit(1.5), 3.0);
  EXPECT_LT(membrane_areal_mass_limit(1.5), 6.0);
}

TEST(StabilityAdvice, ACorotationalTypePastThePapersTimeStepIsWarned) {
  // Guards the corotated shell's time-step rule (test
  // Corotation.AStiffShellNeedsThePapersTimeStep): the red cell of the CI suspension (dt = 0.058
  // T_min) passes quietly, the stiff shell of that test (0.37 T_min) is warned; the linear shell is
  // not, at any dt.
  const SurfaceMesh mesh = rbc_surface(16.0, 2.0);
  ShellSection stiff;
  stiff.material = {1.0, 0.48, 1.0};
  stiff.thickness = 0.3;
  auto warned = [&](const ShellSection& s, bool corotational) {
    FeTypeOptions opt;
    opt.corotational = corotational;
    TypeDescription d;
    d.name = "rbc";
    d.kind = TypeKind::Shell;
    d.fe =
        std::make_shared<FeParticleType>("rbc", FeModel::shell_model(mesh, s), mesh.triangles, opt);
    d.quality = quality(mesh);
    d.shell = s;
    const auto file =
        std::filesystem::temp_directory_path() / ("advice_" + std::to_string(::getpid()) + ".log");
    lbfea::coupling::Log log;
    log.open(file, "test");
    const nlohmann::json j = advise_type(d, {}, log);
    EXPECT_EQ(j.value("corotational", !corotational), corotational);
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    std::filesystem::remove(file);
    return text.str().find("corotational with dt / T_min") != std::string::npos;
  };
  EXPECT_FALSE(warned(from_membrane(0.036, 0.0058, 0.48, 6.0), true));
  EXPECT_TRUE(warned(stiff, true));
  EXPECT_FALSE(warned(stiff, false));
}

TEST(Verification, CoupledStudiesAreThePaperChecksAndThePair) {
  // Guards the table: the paper's coupled checks (3.1, 3.2, 3.3, 3.5, Fig. 11's cubic array and
  // 3.6's red cell) and the passing pair of the near-contact model (2.5), each once, none of the
  // standalone studies, each with a check and an evaluation.
  std::vector<Study> ids;
  for (const CoupledStudy& s : coupled_studies()) {
    ids.push_back(s.id);
    EXPECT_NE(s.check, nullptr);
    EXPECT_NE(s.evaluate, nullptr);
  }
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids,
            (std::vector<Study>{Study::CapsuleShear, Study::InflatedSphere, Study::SettlingSphere,
                                Study::SphereStresslet, Study::PairPassing, Study::CubicArray,
                                Study::RbcDeformation}));
}

namespace {

lbfea::coupling::Case write_temp_case(const std::string& name, const std::string& text);

/// Loads cases/<name>.toml with one line replaced (`from` -> `to`), as lbfea-solid validates it.
lbfea::coupling::Case case_with(const std::string& name, const std::string& from,
                                const std::string& to) {
  std::ifstream in(std::string(LBFEA_SOURCE_DIR) + "/cases/" + name + ".toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto pos = text.find(from);
  if (pos == std::string::npos) throw std::runtime_error(name + ": no '" + from + "'");
  text.replace(pos, from.size(), to);
  return write_temp_case(name, text);
}

/// Loads a case written out from `text`, as lbfea-solid validates it.
lbfea::coupling::Case write_temp_case(const std::string& name, const std::string& text) {
  const auto file =
      std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(file) << text;
  auto schema = solid_schema();
  proto::add_coupling_section(schema);
  auto c = lbfea::coupling::Case::load(file, schema);
  std::filesystem::remove(file);
  return c;
}

std::string coupled_check_error(const lbfea::coupling::Case& c) {
  try {
    check_coupled_case(c);
  } catch (const lbfea::coupling::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// Guards the held configuration (Fig. 11): held faces need bodies held in place and the reverse,
// each refusal naming the key to change; held_in_place is for rigid types only; the shipped case
// (both held) passes.
TEST(CoupledCase, AHeldConfigurationNeedsHeldFacesAndHeldBodies) {
  EXPECT_EQ(coupled_check_error(
                case_with("cubic_array_viscosity", "held_in_place = true", "held_in_place = true")),
            "");
  std::string e = coupled_check_error(
      case_with("cubic_array_viscosity", "lees_edwards_offset = \"held\"\ninitial", "initial"));
  EXPECT_NE(e.find("solid.type.held_in_place"), std::string::npos) << e;
  EXPECT_NE(e.find("fluid.lees_edwards_offset = \"held\""), std::string::npos) << e;
  e = coupled_check_error(case_with("cubic_array_viscosity", "held_in_place = true", ""));
  EXPECT_NE(e.find("solid.type.held_in_place"), std::string::npos) << e;
  EXPECT_NE(e.find("images do not follow"), std::string::npos) << e;
  try {
    check_solid_case(case_with("cubic_array_viscosity", "kind = \"rigid\"", "kind = \"shell\""));
    ADD_FAILURE() << "a shell held in place was accepted";
  } catch (const lbfea::coupling::InputError& x) {
    EXPECT_NE(std::string(x.what()).find("held_in_place"), std::string::npos) << x.what();
  }
}

// Guards the red-cell study's refusals (3.6): it needs a cell of shape rbc, its axis along z, and a
// shear flow (walls, faces, or the flow chamber's body force between still walls), and says which.
TEST(CoupledCase, TheRedCellStudyNeedsACellInAShearFlow) {
  EXPECT_EQ(coupled_check_error(case_with("rbc_wheel_shear", "shape = \"rbc\"", "shape = \"rbc\"")),
            "");
  std::string e = coupled_check_error(case_with(
      "rbc_wheel_shear", "shape = \"rbc\"\ndiameter = 16.0", "shape = \"sphere\"\nradius = 8.0"));
  EXPECT_NE(e.find("shape rbc"), std::string::npos) << e;
  e = coupled_check_error(
      case_with("rbc_wheel_shear", "y_high_velocity = [4.167e-3", "y_high_velocity = [-4.167e-3"));
  EXPECT_NE(e.find("needs a shear flow"), std::string::npos) << e;
  e = coupled_check_error(
      case_with("rbc_wheel_shear", "position = [20.0, 32.0, 12.0]",
                "position = [20.0, 32.0, 12.0]\nrotation = [1.5708, 0.0, 0.0]"));
  EXPECT_NE(e.find("rotation"), std::string::npos) << e;
}

TEST(CoupledCase, PlacementMustFitTheChannel) {
  // Guards the placement check: the capsule case's walls are at y = 0 and 32; a capsule of radius 6
  // (6.06 with the volume fit's 1 % margin) must sit with its centre between 7.06 and 24.94; 6.5 is
  // refused naming the position, 16 passes.
  EXPECT_EQ(coupled_check_error(case_with("capsule_shear", "position = [16.0, 16.0, 16.0]",
                                          "position = [16.0, 16.0, 16.0]")),
            "");
  const std::string e = coupled_check_error(
      case_with("capsule_shear", "position = [16.0, 16.0, 16.0]", "position = [16.0, 6.5, 16.0]"));
  EXPECT_NE(e.find("solid.particle.position"), std::string::npos) << e;
  // The capsule mesh's own extent: radius 6 scaled out by the volume fit to 6.069 (the 1 % margin
  // the check once added to the radius fell short of it).
  EXPECT_NE(e.find("between 7.069"), std::string::npos) << e;
}

TEST(CoupledCase, PlacementUsesTheTurnedShapesExtent) {
  // Guards the placement of flat shapes: an RBC (D = 24, Evans-Fung thickness 7.8) lying flat in
  // the x-z plane (rotation pi/2 about x: its body z, the thin axis, along y) fits a channel 12
  // high, which its bounding sphere (radius 12) would not; standing on edge it is refused naming
  // its half-extent along y (the mesh's, 12.08). Tilted 45 degrees about x it spans 2 x 9.72
  // along y and fits a channel 23 high (with a spacing each side; 21 is refused), which the box
  // around its turned body box (half 0.707 x (12.1 + 3.9) = 11.4, needing 24.7) would refuse: a
  // packing's CSV puts cells like that a spacing from the walls.
  const std::string flat =
      "[run]\nsteps = 1\n[fluid]\nnx = 32\nny = 12\nnz = 32\ny_low = \"moving_wall\"\n"
      "y_low_velocity = [-0.001, 0.0, 0.0]\ny_high = \"moving_wall\"\n"
      "y_high_velocity = [0.001, 0.0, 0.0]\n[solid]\n[[solid.type]]\nname = \"rbc\"\n"
      "kind = \"shell\"\nshape = \"rbc\"\ndiameter = 24.0\nl_fea = 2.0\n"
      "membrane_shear_modulus = 0.02\nbending_stiffness = 0.0044\nnu = 0.48\nrho = 15.0\n"
      "[[solid.particle]]\ntype = \"rbc\"\nposition = [16.0, 6.0, 16.0]\n";
  EXPECT_EQ(
      coupled_check_error(write_temp_case("rbc_flat", flat + "rotation = [1.5707963267948966, "
                                                             "0.0, 0.0]\n")),
      "");
  const std::string e = coupled_check_error(write_temp_case("rbc_edge", flat));
  EXPECT_NE(e.find("half-extent 12.08"), std::string::npos) << e;
  std::string tilted = flat;
  tilted.replace(tilted.find("ny = 12"), 7, "ny = 23");
  tilted.replace(tilted.find("position = [16.0, 6.0, 16.0]"), 28, "position = [16.0, 11.5, 16.0]");
  EXPECT_EQ(coupled_check_error(write_temp_case("rbc_tilted", tilted + "rotation = "
                                                                       "[0.7853981633974483, "
                                                                       "0.0, 0.0]\n")),
            "");
  tilted.replace(tilted.find("ny = 23"), 7, "ny = 21");
  tilted.replace(tilted.find("position = [16.0, 11.5, 16.0]"), 29, "position = [16.0, 10.5, 16.0]");
  const std::string narrow = coupled_check_error(
      write_temp_case("rbc_tilted_narrow", tilted + "rotation = [0.7853981633974483, 0.0, 0.0]\n"));
  EXPECT_NE(narrow.find("along y"), std::string::npos) << narrow;
}

TEST(CoupledCase, ParticleLargerThanAPeriodicBoxIsRefused) {
  // Guards: a particle wider than a periodic extent would overlap its own image (capsule box: z is
  // periodic, 32 wide; a radius of 17 does not fit it, nor the walls).
  const std::string e =
      coupled_check_error(case_with("capsule_shear", "radius = 6.0", "radius = 17.0"));
  EXPECT_NE(e.find("solid.particle"), std::string::npos) << e;
}

TEST(CoupledCase, NearContactNeedsAVelocityScaleWithoutShear) {
  // Guards: A_c = 6 pi mu R U needs U; a scene without moving walls has no gamma-dot R to take it
  // from, so contact.velocity_scale = 0 is refused naming the key (the head-on case gives 0.002).
  EXPECT_EQ(coupled_check_error(case_with("head_on_collision", "\nvelocity_scale = 0.002",
                                          "\nvelocity_scale = 0.002")),
            "");
  const std::string e = coupled_check_error(
      case_with("head_on_collision", "\nvelocity_scale = 0.002", "\nvelocity_scale = 0.0"));
  EXPECT_NE(e.find("contact.velocity_scale"), std::string::npos) << e;
  // With shear (the passing pair) the default 0 takes gamma-dot R.
  EXPECT_EQ(coupled_check_error(case_with("pair_passing", "enabled = true", "enabled = true")), "");
}
