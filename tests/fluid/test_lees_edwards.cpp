// Lees-Edwards shear-periodic faces (paper 2.6, fluid_lbm/boundary/lees_edwards.hpp) against exact
// solutions of a shear-periodic layer (docs/formulas.md, "Lees-Edwards"):
//  - uniform shear u_x = gammadot (y - H/2): a steady state that the faces must carry exactly;
//  - start-up from rest: the Fourier series of fluid_lbm/analytic/analytic.hpp (ShearStartup);
//  - a sheared wave w(x, y, t) e_z (velocity along the vorticity axis) on the uniform shear, an
//    exact Navier-Stokes solution (the Kelvin mode: its wavevector tilts, k_y(t) = k_y0 - k_x
//    gammadot t, and it decays as exp(-nu int k^2 dt)); it varies along x, so it is the check that
//    sees the interpolation at non-integer offsets.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "fluid_lbm/analytic/compare.hpp"
#include "fluid_lbm/boundary/lees_edwards.hpp"
#include "fluid_lbm/solver/fluid_solver.hpp"
#include "fluid_test_util.hpp"

using namespace lbfea::fluid;
using test::fitted_order;

namespace {

constexpr double kPi = std::numbers::pi;

FluidParams sheared_box(int nx, int ny, int nz, double gammadot,
                        CollisionKind k = CollisionKind::Bgk, double tau = 0.8) {
  FluidParams p;
  p.grid = Grid(nx, ny, nz);
  p.collision = k;
  p.tau = tau;
  p.faces.at(1, 0).kind = FaceKind::LeesEdwards;
  p.faces.at(1, 1).kind = FaceKind::LeesEdwards;
  p.faces.lees_edwards_velocity = gammadot * ny;
  return p;
}

/// The largest |u_x - gammadot (y + 1/2 - H/2) - g_x t| over the box, relative to U = gammadot H.
double uniform_shear_error(const FluidSolver& s, double gammadot, double gx = 0.0) {
  const Grid& g = s.params().grid;
  std::vector<double> rho, u;
  s.macroscopic(rho, u);
  double e = 0.0;
  const double t = double(s.time());
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const std::size_t k = std::size_t(x) + std::size_t(g.nx) * (y + std::size_t(g.ny) * z);
        const double exact = analytic::uniform_shear(y + 0.5, g.ny, gammadot) + gx * t;
        e = std::max(
            {e, std::abs(u[3 * k] - exact), std::abs(u[3 * k + 1]), std::abs(u[3 * k + 2])});
      }
  return e / (gammadot * g.ny);
}

/// The sheared wave on the uniform shear of a box N x N x 1 (see the header).
struct ShearedWave {
  double gammadot, H, Lx, nu, amplitude;
  double kx() const { return 2.0 * kPi / Lx; }
  double ky0() const { return 2.0 * kPi / H; }
  double w(double x, double y, double t) const {
    const double ky = ky0() - kx() * gammadot * t;
    // int_0^t (kx^2 + ky(s)^2) ds
    const double integral =
        kx() * kx() * t + (std::pow(ky0(), 3) - std::pow(ky, 3)) / (3.0 * kx() * gammadot);
    return amplitude * std::exp(-nu * integral) *
           std::cos(kx() * (x + 0.5 * gammadot * H * t) + ky * y);
  }
};

/// The steady uniform shear u_x = gammadot (y + 1/2 - H/2) as an initial field.
InitialField uniform_shear_field(int H, double gammadot) {
  return [=](int, int y, int) {
    NodeState n;
    n.u = {analytic::uniform_shear(y + 0.5, H, gammadot), 0.0, 0.0};
    return n;
  };
}

NodeState sheared_wave_state(const ShearedWave& wave, int x, int y) {
  NodeState n;
  n.u = {analytic::uniform_shear(y + 0.5, wave.H, wave.gammadot), 0.0,
         wave.w(x + 0.5, y + 0.5, 0.0)};
  return n;
}

/// RMS(w - exact) / RMS(exact) at the solver's time.
double sheared_wave_error(const FluidSolver& s, const ShearedWave& wave) {
  const Grid& g = s.params().grid;
  std::vector<double> rho, u;
  s.macroscopic(rho, u);
  double e = 0.0, n = 0.0;
  for (int y = 0; y < g.ny; ++y)
    for (int x = 0; x < g.nx; ++x) {
      const std::size_t k = std::size_t(x) + std::size_t(g.nx) * y;
      const double exact = wave.w(x + 0.5, y + 0.5, double(s.time()));
      e += (u[3 * k + 2] - exact) * (u[3 * k + 2] - exact);
      n += exact * exact;
    }
  return std::sqrt(e / n);
}

}  // namespace

TEST(LeesEdwards, OffsetIsUtReducedToTheBox) {
  EXPECT_DOUBLE_EQ(lees_edwards_offset(0.25, 3, 8), 0.75);
  EXPECT_DOUBLE_EQ(lees_edwards_offset(0.25, 37, 8), 1.25);
  EXPECT_DOUBLE_EQ(lees_edwards_offset(-0.25, 3, 8), 7.25);
}

// The uniform shear is a steady state of the lattice Boltzmann equation in the bulk, and the faces
// must continue it into both images exactly: the largest velocity error over 10^4 steps stays at
// round-off. The shear rates give offsets that are not whole nodes at almost every step (0.0192 and
// 0.0768 per step). Bound: 1e-12 U in double (an error O(1e-16) per step would have to grow
// 10^4-fold to reach it; a wrong transform or interpolation weight gives O(1e-3) within 100 steps);
// 2e-6 U in float (24-bit deviations: a few ulp of f - w ~ 1e-7, accumulated).
TEST(LeesEdwards, UniformShearStaysExact) {
  for (CollisionKind k : {CollisionKind::Bgk, CollisionKind::Trt})
    for (Precision prec : {Precision::Double, Precision::Float})
      for (double gammadot : {8e-4, 3.2e-3}) {
        auto s = FluidSolver::create(sheared_box(6, 24, 3, gammadot, k), prec);
        s->initialize(uniform_shear_field(24, gammadot));
        double worst = 0.0;
        for (int block = 0; block < 10; ++block) {
          s->advance(1000);
          worst = std::max(worst, uniform_shear_error(*s, gammadot));
        }
        const double bound = prec == Precision::Double ? 1e-12 : 2e-6;
        EXPECT_LT(worst, bound) << (k == CollisionKind::Bgk ? "bgk" : "trt")
                                << (prec == Precision::Double ? " double" : " float")
                                << " gammadot " << gammadot;
        const Diagnostics d = s->diagnose();
        const double mass_bound = prec == Precision::Double ? 1e-13 : 1e-6;
        EXPECT_LT(std::abs(d.mass / (6.0 * 24 * 3) - 1.0), mass_bound);
      }
}

// Guards fluid.lees_edwards_offset = "held" (the cubic array of Fig. 11): the offset stays 0 but
// the faces still carry the velocity jump, so the uniform shear stays exact (round-off, as above);
// without the jump it would decay towards rest within a few thousand steps (the wrong reading
// below loses 0.1 U in 2000), and the held offset reads 0 at any time.
TEST(LeesEdwards, AHeldOffsetKeepsTheVelocityJump) {
  FluidParams p = sheared_box(6, 24, 3, 8e-4);
  p.faces.lees_edwards_offset_held = true;
  EXPECT_EQ(p.faces.lees_edwards_offset_velocity(), 0.0);
  EXPECT_EQ(lees_edwards_offset(p.faces.lees_edwards_offset_velocity(), 12345, 6), 0.0);
  auto s = FluidSolver::create(p, Precision::Double);
  s->initialize(uniform_shear_field(24, 8e-4));
  s->advance(2000);
  EXPECT_LT(uniform_shear_error(*s, 8e-4), 1e-12);
}

// Decides the paper's "U = +-gammadot L2 / 2" (2.6): taken as the velocity jump of the transform,
// the uniform shear is not continued and decays towards half the shear rate; the jump must be
// gammadot L2 (the uniform-shear test above). The wrong reading's error after 2000 steps is of
// order 0.1 U (the profile relaxes at nu (2 pi / H)^2 ~ 7e-3 per step); 0.02 U separates them.
TEST(LeesEdwards, HalfTheJumpDoesNotCarryTheShear) {
  const double gammadot = 1e-3;
  FluidParams p = sheared_box(4, 24, 1, gammadot);
  p.faces.lees_edwards_velocity = 0.5 * gammadot * 24;
  auto s = FluidSolver::create(p, Precision::Double);
  s->initialize(uniform_shear_field(24, gammadot));
  s->advance(2000);
  EXPECT_GT(uniform_shear_error(*s, gammadot), 0.02);
}

// Guo forcing with Lees-Edwards faces: a uniform body force along x on the uniform shear
// accelerates the whole layer, u = shear + g t (Galilean invariance of the transform: it uses the
// velocity the collision sees, force included). Bound as in UniformShearStaysExact, double.
TEST(LeesEdwards, BodyForceAcceleratesTheShearedLayerUniformly) {
  const double gammadot = 1.6e-3, gx = 2e-7;
  FluidParams p = sheared_box(5, 20, 2, gammadot, CollisionKind::Trt);
  p.body_force = {gx, 0.0, 0.0};
  auto s = FluidSolver::create(p, Precision::Double);
  s->initialize(uniform_shear_field(20, gammadot));
  s->advance(5000);
  EXPECT_LT(uniform_shear_error(*s, gammadot, gx), 1e-12);
}

// Start-up from rest against the Fourier series, at the same diffusive time nu t / H^2 = 0.02 on
// H = 16, 32, 64 (tau = 0.8, U = gammadot H = 0.04 at every H). The sawtooth start has a jump at
// the faces, so the early error is set by how the lattice resolves it; measured order printed, and
// held to 2 +- 0.3 (the lattice Boltzmann method is second order in space under diffusive scaling),
// with the H = 64 error below 1 % of the RMS velocity.
TEST(LeesEdwards, StartUpFollowsTheFourierSolutionAtSecondOrder) {
  const std::vector<int> H = {16, 32, 64};
  std::vector<double> err;
  for (int h : H) {
    const double gammadot = 0.04 / h;
    auto s = FluidSolver::create(sheared_box(2, h, 1, gammadot), Precision::Double);
    s->initialize([](int, int, int) { return NodeState{}; });
    const double nu = 0.1;
    s->advance(std::lround(0.02 * h * h / nu));
    err.push_back(analytic::compare_shear_startup(*s).relative_error);
    EXPECT_LT(std::abs(s->diagnose().mass / (2.0 * h) - 1.0), 1e-13);
  }
  const double order = fitted_order(H, err);
  std::printf("shear start-up: errors %.3e %.3e %.3e, fitted order %.3f\n", err[0], err[1], err[2],
              order);
  EXPECT_NEAR(order, 2.0, 0.3);
  EXPECT_LT(err.back(), 0.01);
}

/// The sheared wave's error on N x N x 1 boxes, N = 24, 48, 96, under diffusive scaling: tau = 0.8,
/// the run ends at nu t (2 pi / N)^2 = 1 with a total strain gammadot t = 0.5 (the wavevector tilts
/// by half its length), amplitude 1e-3 (linear regime).
std::vector<double> sheared_wave_errors(LeesEdwardsInterpolation interpolation) {
  std::vector<double> err;
  for (int n : {24, 48, 96}) {
    const double nu = 0.1;
    const long steps = std::lround(n * n / (nu * 4.0 * kPi * kPi));
    const double gammadot = 0.5 / double(steps);
    const ShearedWave wave{gammadot, double(n), double(n), nu, 1e-3};
    FluidParams p = sheared_box(n, n, 1, gammadot);
    p.faces.lees_edwards_interpolation = interpolation;
    auto s = FluidSolver::create(p, Precision::Double);
    s->initialize([&](int x, int y, int) { return sheared_wave_state(wave, x, y); });
    s->advance(steps);
    err.push_back(sheared_wave_error(*s, wave));
  }
  return err;
}

// The sheared wave sees the interpolation: it varies along x, and the images' offset is not a whole
// number of nodes. With cubic interpolation (the default) the method keeps its second order:
// fitted order 2 +- 0.3 and the N = 96 error below 0.1 % (without shear, i.e. no interpolation,
// the same wave gives 7.1e-4 at N = 96: the faces add almost nothing).
TEST(LeesEdwards, ShearedWaveConvergesAtSecondOrderWithCubicInterpolation) {
  const std::vector<double> err = sheared_wave_errors(LeesEdwardsInterpolation::Cubic);
  const double order = fitted_order({24, 48, 96}, err);
  std::printf("sheared wave, cubic: errors %.3e %.3e %.3e, fitted order %.3f\n", err[0], err[1],
              err[2], order);
  EXPECT_NEAR(order, 2.0, 0.3);
  EXPECT_LT(err.back(), 1e-3);
}

// Why cubic is the default: linear interpolation acts as a numerical diffusion of O(1) lattice
// units on the one layer it touches, a fraction 1/N of the box, so the global error is first order
// (measured 1.2). The test holds the measured order below 1.5 so that the header's statement stays
// true (were linear to become second order, the default should be revisited).
TEST(LeesEdwards, LinearInterpolationIsFirstOrder) {
  const std::vector<double> err = sheared_wave_errors(LeesEdwardsInterpolation::Linear);
  const double order = fitted_order({24, 48, 96}, err);
  std::printf("sheared wave, linear: errors %.3e %.3e %.3e, fitted order %.3f\n", err[0], err[1],
              err[2], order);
  EXPECT_LT(order, 1.5);
  EXPECT_GT(order, 0.8);
}

// Mass over 10^4 steps of a flow that is not uniform along x (the sheared wave at a large
// amplitude, a density wave on top): the interpolation and the Galilean terms conserve it exactly,
// so the drift is round-off of a sum of 4608 deviations, bound 1e-13 relative.
TEST(LeesEdwards, MassIsKept) {
  const double gammadot = 2e-3;
  const ShearedWave wave{gammadot, 32.0, 24.0, 0.1, 0.01};
  auto s = FluidSolver::create(sheared_box(24, 32, 6, gammadot), Precision::Double);
  s->initialize([&](int x, int y, int z) {
    NodeState n = sheared_wave_state(wave, x, y);
    n.rho = 1.0 + 1e-3 * std::sin(2.0 * kPi * (x + 0.5) / 24.0) * std::cos(2.0 * kPi * z / 6.0);
    return n;
  });
  const double m0 = s->diagnose().mass;
  s->advance(10000);
  const Diagnostics d = s->diagnose();
  EXPECT_TRUE(d.finite);
  EXPECT_LT(std::abs(d.mass - m0) / m0, 1e-13);
}

// The faces run on all threads and give the same populations on 1 and 2 (a box above the parallel
// threshold, the sheared wave with Guo forcing).
TEST(LeesEdwards, BitIdenticalForOneAndTwoThreads) {
  const double gammadot = 1.3e-3;
  const ShearedWave wave{gammadot, 32.0, 32.0, 0.1, 0.01};
  std::vector<std::byte> state[2];
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    FluidParams p = sheared_box(32, 32, 18, gammadot, CollisionKind::Trt);
    p.body_force = {1e-6, 0.0, 2e-7};
    auto s = FluidSolver::create(p, Precision::Double);
    s->initialize([&](int x, int y, int) { return sheared_wave_state(wave, x, y); });
    s->advance(101);
    s->save(state[threads - 1]);
  }
  omp_set_num_threads(saved);
  EXPECT_TRUE(state[0] == state[1]);
}

// The momentum flux through a lattice plane (FluidSolver::x_momentum_flux, the fluid's side of the
// bulk-stress cross-check) is the viscous stress: -rho nu gammadot at every plane of the uniform
// shear between Lees-Edwards faces and of plane Couette flow between moving walls, to round-off
// (bound 1e-10 relative: both are exact steady states; the Couette run starts from the linear
// profile and needs a few hundred steps for its non-equilibrium part to settle at round-off).
TEST(LeesEdwards, MomentumFluxThroughAPlaneIsTheViscousStress) {
  const double gammadot = 1.6e-3, nu = 0.1;
  auto s = FluidSolver::create(sheared_box(4, 20, 2, gammadot), Precision::Double);
  s->initialize(uniform_shear_field(20, gammadot));
  FluidParams wall = sheared_box(4, 20, 2, gammadot);
  for (int side = 0; side < 2; ++side) {
    wall.faces.at(1, side).kind = FaceKind::MovingWall;
    wall.faces.at(1, side).velocity = {(side ? 0.5 : -0.5) * gammadot * 20, 0.0, 0.0};
  }
  wall.faces.lees_edwards_velocity = 0.0;
  auto c = FluidSolver::create(wall, Precision::Double);
  c->initialize(uniform_shear_field(20, gammadot));
  s->advance(2000);
  c->advance(2000);
  for (const FluidSolver* solver : {s.get(), c.get()})
    for (int y = 0; y < 19; ++y)
      EXPECT_NEAR(-solver->x_momentum_flux(y) / (nu * gammadot), 1.0, 1e-10) << "plane " << y;
}
