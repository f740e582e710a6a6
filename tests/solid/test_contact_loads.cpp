// The near-contact forces in the solid's step (solid_fea/coupled/contact_loads.hpp): the t + 1
// iteration of (2.19) on particles with no fluid around them (the fluid's loads are zero), so that
// what happens is the model's alone: two rigid spheres driven together are stopped by lubrication
// and contact without overlapping; the force the step used is the force of the state it ended in;
// separated particles take one plain step; and for approaching capsules the explicit use of the
// time-t force (contact.max_iterations = 1) fails where the iteration does not, as the paper says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "coupling_protocol/run/run.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/contact_loads.hpp"
#include "solid_fea/coupled/scene.hpp"

using namespace lbfea::solid;
namespace proto = lbfea::coupling::protocol;

namespace {

/// Two particles of `type` (a [[solid.type]] table) at x = 20 -+ (R + gap/2), moving towards each
/// other at `speed` each, in a periodic 64 x 40 x 40 box of tau = 1.
lbfea::coupling::Case two_particles(const std::string& type, double R, double gap, double speed,
                                    const std::string& contact) {
  const double d = R + 0.5 * gap;
  std::ostringstream t;
  t << "[run]\nsteps = 10\n[fluid]\nnx = 64\nny = 40\nnz = 40\ntau = 1.0\n"
    << "[contact]\n"
    << contact << "\n[solid]\n"
    << type << "\n[[solid.particle]]\ntype = \"p\"\nposition = [" << 32 - d
    << ", 20.0, 20.0]\nvelocity = [" << speed << ", 0.0, 0.0]\n"
    << "[[solid.particle]]\ntype = \"p\"\nposition = [" << 32 + d << ", 20.0, 20.0]\nvelocity = ["
    << -speed << ", 0.0, 0.0]\n";
  const auto file =
      std::filesystem::temp_directory_path() / ("contact_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(file) << t.str();
  auto schema = solid_schema();
  proto::add_coupling_section(schema);
  auto c = lbfea::coupling::Case::load(file, schema);
  std::filesystem::remove(file);
  return c;
}

const char* kRigid =
    "[[solid.type]]\nname = \"p\"\nkind = \"rigid\"\nshape = \"sphere\"\nradius = 5.0\n"
    "l_fea = 1.5\nrho = 1.0\n";

struct Outcome {
  std::vector<double> gap;  ///< centre distance - 2 R, per step
  nlohmann::json report;
  std::string failure;
};

/// Steps the scene `steps` times under the near-contact forces alone.
Outcome run(const lbfea::coupling::Case& c, long steps, double R) {
  lbfea::coupling::Log log;
  const proto::FlowScales flow = proto::flow_scales(c);
  CoupledScene scene = build_scene(c, proto::read_coupling(c), flow, log, flow.whole_box());
  ContactLoads contact(c, scene, flow, {});
  std::vector<NodalForces> none(std::size_t(scene.size()));
  Outcome r;
  try {
    for (long s = 0; s < steps; ++s) {
      contact.step(scene.system, none, s);
      r.gap.push_back((scene.system.pose(1).centre - scene.system.pose(0).centre).norm() - 2 * R);
      for (long p = 0; p < scene.size(); ++p)
        if (!scene.system.positions(p).allFinite()) throw std::runtime_error("non-finite state");
    }
  } catch (const lbfea::coupling::NumericalInstability& e) {
    r.failure = e.check();
  } catch (const std::exception& e) {
    r.failure = e.what();
  }
  r.report = contact.report();
  return r;
}

}  // namespace

// Two rigid spheres (R = 5, rho = 1) start 1 apart closing at 0.01 each, with nothing but the
// near-contact forces: lubrication (a dashpot growing as 1/g) takes their momentum, so they stop
// short of each other without overlap (the model throws on overlap), the gap never below zero and
// the step's iteration converging (no unconverged step) in a few re-solves. The velocity scale is a
// tenth of the approach speed: a collision at ten times the scene's scale (the hard case).
TEST(ContactLoads, RigidSpheresDrivenTogetherStopWithoutOverlap) {
  const auto c = two_particles(kRigid, 5.0, 1.0, 0.01, "enabled = true\nvelocity_scale = 0.001");
  const Outcome r = run(c, 400, 5.0);
  ASSERT_EQ(r.failure, "");
  double lo = 1e9;
  for (double g : r.gap) lo = std::min(lo, g);
  std::printf("smallest ideal gap %.4f, %s\n", lo, r.report.dump().c_str());
  EXPECT_GT(lo, 0.0);
  EXPECT_EQ(r.report["unconverged_steps"], 0);
  EXPECT_GT(r.report["steps_with_links"].get<long>(), 0);
  EXPECT_LE(r.report["iterations_max"].get<long>(), 10);
  // Stopped: the gap at the end within 1e-3 of its value 100 steps before.
  EXPECT_NEAR(r.gap.back(), r.gap[r.gap.size() - 100], 1e-3);
}

// Without the model the same spheres pass through each other: the test above is not vacuous.
TEST(ContactLoads, WithoutTheModelTheSpheresOverlap) {
  const auto c = two_particles(kRigid, 5.0, 1.0, 0.01, "enabled = false");
  const Outcome r = run(c, 400, 5.0);
  EXPECT_LT(r.gap.back(), -1.0);
  EXPECT_EQ(r.report["enabled"], false);
}

// Far apart, a step is one plain step: no link, no iteration.
TEST(ContactLoads, SeparatedParticlesTakeOnePlainStep) {
  const auto c = two_particles(kRigid, 5.0, 6.0, 0.001, "enabled = true\nvelocity_scale = 0.001");
  const Outcome r = run(c, 20, 5.0);
  ASSERT_EQ(r.failure, "");
  EXPECT_EQ(r.report["steps_with_links"], 0);
  EXPECT_EQ(r.report["links_max"], 0);
}

// Paper 2.5: "using U_app and g at time t leads to instability as deformable particles approach
// one another". Two light capsules (shell, R = 5, thin and soft) closing at 0.01 each: with
// contact.max_iterations = 1 the step uses the time-t force (the explicit scheme) and the run
// fails (overlap or a non-finite state); iterated to t + 1 it does not.
TEST(ContactLoads, ExplicitForceFailsForApproachingCapsulesTheIterationDoesNot) {
  const std::string capsule =
      "[[solid.type]]\nname = \"p\"\nkind = \"shell\"\nshape = \"sphere\"\nradius = 5.0\n"
      "l_fea = 1.5\nnu = 0.48\nthickness = 0.2\nrho = 1.0\nE = 0.05\n";
  const auto explicit_case = two_particles(
      capsule, 5.0, 0.6, 0.01, "enabled = true\nvelocity_scale = 0.001\nmax_iterations = 1");
  const auto iterated_case =
      two_particles(capsule, 5.0, 0.6, 0.01, "enabled = true\nvelocity_scale = 0.001");
  const Outcome e = run(explicit_case, 300, 5.0);
  const Outcome i = run(iterated_case, 300, 5.0);
  std::printf("explicit: %s; iterated: %s %s\n", e.failure.c_str(), i.failure.c_str(),
              i.report.dump().c_str());
  EXPECT_NE(e.failure, "");
  EXPECT_EQ(i.failure, "");
}
