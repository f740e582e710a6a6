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
  links_.resize(first_.back());
#pragma omp parallel for schedule(dynamic) if (n > 1)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    std::size_t at = first_[std::size_t(p)];
    for (const LinkCut& cut : boundary.cuts(std::size_t(p))) {
      proto::Link& l = links_[at];
      l = proto::Link{};
      l.particle = std::uint32_t(p);
      l.triangle = std::uint32_t(cut.triangle);
      l.bary[0] = cut.b1;
      l.bary[1] = cut.b2;
      for (int a = 0; a < 3; ++a) l.force[a] = fresh_ ? 0.0 : acc_[at][a];
      ++at;
    }
  }
  if (slot.traffic() == proto::Traffic::Links) {
    std::span<proto::Link> dst = slot.add_links(links_.size());
    std::copy(links_.begin(), links_.end(), dst.begin());
    return;
  }
  std::span<double> dst = slot.nodal();
  std::fill(dst.begin(), dst.end(), 0.0);
#pragma omp parallel for schedule(dynamic) if (n > 1)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    const std::size_t first = first_[std::size_t(p)], count = first_[std::size_t(p) + 1] - first;
    const auto& e = scene.particles[std::size_t(p)];
    proto::spread_links(std::span(links_).subspan(first, count),
                        {surfaces[std::size_t(p)].xyz, surfaces[std::size_t(p)].triangles},
                        proto::Spreading::Linear, 0.0,
                        dst.subspan(3 * e.node_offset, 3 * std::size_t(e.n_nodes)));
  }
}

}  // namespace lbfea::fluid
