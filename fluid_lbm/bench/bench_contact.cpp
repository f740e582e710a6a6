// bench-contact-bin: what the near-contact model (paper 2.5, coupling_protocol/contact/) costs per
// step, beside one fluid step of the same box, measured in the same run: N solid spheres of R = 5
// (geodesic, l_FEA 1.8) on a jittered simple-cubic array in a periodic box at volume fraction phi,
// so that every sphere has neighbours within a link (phi = 0.4: mean gap 0.94); one thread, double.
//   step_ms     one fluid step of the box, no particle (the bound the issue sets: link work and FEA
//               each no more than the lattice step);
//   contact_ms  one NearContact::evaluate of all N surfaces searched from scratch (contact.skin
//               = 0: the cell-list pair search, the lattice lines across every close pair, the
//               forces); a coupled step evaluates it once at t and once per t + 1 iteration;
//   listed_ms   the same with the candidate lists (the default skin), once they are built: what
//               an evaluation costs while no surface has moved a skin (the surfaces here do not
//               move; a moving scene also pays a list build every skin / speed steps per pair,
//               which bench-suspension's rows include);
//   us/particle contact_ms / N, and listed_ms / N: flat in N if the search grows with N, not N^2.
// Usage: bench-contact-bin [--json] [--quick]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/contact/near_contact.hpp"
#include "fluid_lbm/particle/icosphere.hpp"
#include "fluid_lbm/solver/fluid_solver.hpp"

using namespace lbfea;
namespace contact = coupling::contact;

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

int main(int argc, char** argv) {
  bool json = false, quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0)
      json = true;
    else if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else {
      std::fprintf(stderr, "usage: bench-contact-bin [--json] [--quick]\n");
      return 2;
    }
  }
  omp_set_num_threads(1);
  const double R = 5.0, phi = 0.4;
  const int reps = quick ? 3 : 10;
  const std::vector<int> sides = quick ? std::vector<int>{2, 3} : std::vector<int>{2, 3, 4};
  nlohmann::json rows = nlohmann::json::array();
  if (!json)
    std::printf("%6s %6s %6s %8s %10s %12s %12s %10s %10s %12s %10s\n", "N", "box", "pairs",
                "links", "step_ms", "contact_ms", "us/particle", "ratio", "listed_ms",
                "us/particle", "ratio");
  for (int m : sides) {
    const int N = m * m * m;
    const double cell = std::cbrt(4.0 / 3.0 * M_PI * R * R * R / phi);
    const long L = std::lround(cell * m);
    const double a = double(L) / m;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.2, 0.2);
    std::vector<fluid::TriangleMesh> meshes;
    std::vector<std::vector<double>> vel;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j)
        for (int k = 0; k < m; ++k) {
          const std::array<double, 3> c{(i + 0.5) * a + jitter(rng), (j + 0.5) * a + jitter(rng),
                                        (k + 0.5) * a + jitter(rng)};
          meshes.push_back(fluid::geodesic_sphere(3, R, c));
          vel.emplace_back(meshes.back().xyz.size(), 0.0);
          for (std::size_t n = 0; n < vel.back().size(); ++n) vel.back()[n] = 1e-3 * jitter(rng);
        }
    std::vector<std::span<const std::int32_t>> topo;
    std::vector<contact::Surface> bodies;
    for (std::size_t p = 0; p < meshes.size(); ++p) {
      topo.emplace_back(meshes[p].triangles);
      bodies.push_back({meshes[p].xyz, vel[p], meshes[p].triangles, R});
    }
    // Best of `reps` evaluations with the given skin (0: from scratch; else lists, built by the
    // first evaluation, which is left out).
    const auto evaluate = [&](double skin, contact::ContactSummary& summary) {
      contact::ContactSettings s;
      s.enabled = true;
      s.skin = skin;
      contact::NearContact nc(s,
                              contact::Box::from_region(
                                  coupling::protocol::Region::whole({L, L, L}, {true, true, true})),
                              1.0 / 6.0, 1e-3, topo);
      if (skin > 0.0) nc.evaluate(bodies, 0);
      double best = 1e30;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        nc.evaluate(bodies, 0);
        best = std::min(best, ms_since(t0));
      }
      summary = nc.summary();
      return best;
    };
    contact::ContactSummary sum, listed_sum;
    const double best = evaluate(0.0, sum);
    const double listed = evaluate(contact::ContactSettings{}.skin, listed_sum);
    if (listed_sum.links != sum.links || listed_sum.pairs != sum.pairs) {
      std::fprintf(stderr, "bench-contact: the lists found %lld links, the search %lld\n",
                   (long long)listed_sum.links, (long long)sum.links);
      return 1;
    }
    fluid::FluidParams p;
    p.grid = fluid::Grid(int(L), int(L), int(L));
    p.tau = 1.0;
    auto solver = fluid::FluidSolver::create(p, fluid::Precision::Double);
    solver->initialize([](int, int, int) { return fluid::NodeState{}; });
    solver->advance(2);
    double step = 1e30;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      solver->advance(2);
      step = std::min(step, ms_since(t0) / 2.0);
    }
    rows.push_back({{"particles", N},
                    {"box", L},
                    {"phi", phi},
                    {"pairs", sum.pairs},
                    {"links", sum.links},
                    {"step_ms", step},
                    {"contact_ms", best},
                    {"contact_us_per_particle", best * 1e3 / N},
                    {"contact_over_step", best / step},
                    {"listed_ms", listed},
                    {"listed_us_per_particle", listed * 1e3 / N},
                    {"listed_over_step", listed / step}});
    if (!json)
      std::printf("%6d %6ld %6lld %8lld %10.3f %12.3f %12.1f %10.3f %10.3f %12.1f %10.3f\n", N, L,
                  (long long)sum.pairs, (long long)sum.links, step, best, best * 1e3 / N,
                  best / step, listed, listed * 1e3 / N, listed / step);
  }
  if (json)
    std::printf(
        "%s\n",
        nlohmann::json{{"benchmark", "contact"}, {"threads", 1}, {"rows", rows}}.dump(2).c_str());
  return 0;
}
