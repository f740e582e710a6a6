#include "fluid_lbm/coupled/link_traffic.hpp"

#include <algorithm>
#include <span>

#include "coupling_protocol/interface/spreading.hpp"

namespace lbfea::fluid {

namespace proto = coupling::protocol;

// Particles are independent here (each owns its links' accumulator range and its nodes' range of
// the slot), so they are treated in parallel, each with the same arithmetic in the same order as
// on one thread.

void LinkTraffic::start(const ParticleBoundary& boundary) {
  first_.assign(boundary.particle_count() + 1, 0);
  for (std::size_t p = 0; p < boundary.particle_count(); ++p)
    first_[p + 1] = first_[p] + boundary.cuts(p).size();
  acc_.resize(first_.back());  // the first accumulate() overwrites it
  fresh_ = true;
}

void LinkTraffic::accumulate(const ParticleBoundary& boundary, const FluidSolver& solver, long k) {
  const std::ptrdiff_t n = std::ptrdiff_t(boundary.particle_count());
#pragma omp parallel for schedule(dynamic) if (n > 1)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    const std::size_t at = first_[std::size_t(p)];
    boundary.accumulate_link_forces(solver, std::size_t(p), 1.0 / double(k),
                                    std::span(acc_).subspan(at, first_[std::size_t(p) + 1] - at),
                                    fresh_);
  }
  fresh_ = false;
}

void LinkTraffic::publish(const ParticleBoundary& boundary, const proto::Scene& scene,
                          const std::vector<SurfaceState>& surfaces, proto::TractionSlot& slot) {
  const std::ptrdiff_t n = std::ptrdiff_t(boundary.particle_count());
  // Link p's k-th link as the protocol's record (its force: the step's accumulated mean).
  const auto record = [&](std::size_t p, std::size_t k, const LinkCut& cut) {
    proto::Link l{};
    l.particle = std::uint32_t(p);
    l.triangle = std::uint32_t(cut.triangle);
    l.bary[0] = cut.b1;
    l.bary[1] = cut.b2;
    for (int a = 0; a < 3; ++a) l.force[a] = fresh_ ? 0.0 : acc_[first_[p] + k][a];
    return l;
  };
  if (slot.traffic() == proto::Traffic::Links) {
    // Written straight into the exchange's slot.
    const std::span<proto::Link> dst = slot.add_links(first_.back());
#pragma omp parallel for schedule(dynamic) if (n > 1)
    for (std::ptrdiff_t p = 0; p < n; ++p) {
      const auto cuts = boundary.cuts(std::size_t(p));
      for (std::size_t k = 0; k < cuts.size(); ++k)
        dst[first_[std::size_t(p)] + k] = record(std::size_t(p), k, cuts[k]);
    }
    return;
  }
  // Nodal traffic: each particle's links spread to its nodes in chunks that stay in cache (the
  // same records in the same order as whole: the same sums), with no array of all the links.
  std::span<double> dst = slot.nodal();
  std::fill(dst.begin(), dst.end(), 0.0);
  constexpr std::size_t kChunk = 512;
#pragma omp parallel if (n > 1)
  {
    std::vector<proto::Link> chunk;
    chunk.reserve(kChunk);
#pragma omp for schedule(dynamic)
    for (std::ptrdiff_t p = 0; p < n; ++p) {
      const auto cuts = boundary.cuts(std::size_t(p));
      const auto& e = scene.particles[std::size_t(p)];
      const proto::SpreadSurface surface{surfaces[std::size_t(p)].xyz,
                                         surfaces[std::size_t(p)].triangles};
      const std::span<double> out = dst.subspan(3 * e.node_offset, 3 * std::size_t(e.n_nodes));
      for (std::size_t k0 = 0; k0 < cuts.size(); k0 += kChunk) {
        chunk.clear();
        for (std::size_t k = k0; k < std::min(cuts.size(), k0 + kChunk); ++k)
          chunk.push_back(record(std::size_t(p), k, cuts[k]));
        proto::spread_links(chunk, surface, proto::Spreading::Linear, 0.0, out);
      }
    }
  }
}

}  // namespace lbfea::fluid
