#include "fluid_lbm/particle/particle_boundary.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "coupling_protocol/errors/errors.hpp"
#include "fluid_lbm/lattice/d3q19.hpp"

namespace lbfea::fluid {
namespace {

using namespace d3q19;

int wrap_axis(int c, int n) {
  c %= n;
  return c < 0 ? c + n : c;
}

std::array<int, 3> coords(const LatticeExtent& L, std::int64_t k) {
  return {int(k % L.nx), int((k / L.nx) % L.ny), int(k / (std::int64_t(L.nx) * L.ny))};
}

/// The neighbour of node k along c_i, or -1 across a wall face.
std::int64_t neighbour(const LatticeExtent& L, std::int64_t k, int i) {
  auto x = coords(L, k);
  const int n[3] = {L.nx, L.ny, L.nz};
  for (int a = 0; a < 3; ++a) {
    x[a] += c[i][a];
    if (L.periodic[a])
      x[a] = wrap_axis(x[a], n[a]);
    else if (x[a] < 0 || x[a] >= n[a])
      return -1;
  }
  return L.index(x[0], x[1], x[2]);
}

double signed_volume(const SurfaceState& s) {
  double v = 0.0;
  for (std::size_t t = 0; t + 2 < s.triangles.size(); t += 3) {
    const double* a = &s.xyz[3 * std::size_t(s.triangles[t])];
    const double* b = &s.xyz[3 * std::size_t(s.triangles[t + 1])];
    const double* c = &s.xyz[3 * std::size_t(s.triangles[t + 2])];
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6.0;
}

std::size_t nearest_node(const SurfaceState& s, const std::array<double, 3>& p) {
  std::size_t best = 0;
  double d2 = std::numeric_limits<double>::max();
  for (std::size_t n = 0; n < s.xyz.size() / 3; ++n) {
    double d = 0.0;
    for (int a = 0; a < 3; ++a) d += (s.xyz[3 * n + a] - p[a]) * (s.xyz[3 * n + a] - p[a]);
    if (d < d2) {
      d2 = d;
      best = n;
    }
  }
  return best;
}

}  // namespace

namespace {
/// A link's moving-wall mass per step, -6 w_i c_i . u_b.
double moving_wall_mass(const MovingLink& l) {
  return -6.0 * weight(l.dir) *
         (c[l.dir][0] * l.ub[0] + c[l.dir][1] * l.ub[1] + c[l.dir][2] * l.ub[2]);
}
}  // namespace

ParticleBoundary::ParticleBoundary(const FluidParams& fluid, std::vector<ParticleSpec> particles)
    : fluid_(fluid), specs_(std::move(particles)), state_(specs_.size()) {
  const Grid& g = fluid.grid;
  lattice_ = {g.nx,
              g.ny,
              g.nz,
              {fluid.faces.periodic(0), fluid.faces.periodic(1), fluid.faces.periodic(2)}};
  if (fluid.faces.lees_edwards()) {
    lattice_.sheared[1] = true;
    for (State& st : state_)
      st.images = ShearImages(fluid.faces.lees_edwards_velocity,
                              fluid.faces.lees_edwards_offset_velocity(), g.nx, g.ny);
  }
  mask_.assign(std::size_t(g.interior_nodes()), 0);
  if (std::uint64_t(mask_.size()) * Q > std::uint64_t(UINT32_MAX))
    throw std::length_error(
        "particle boundary: the lattice has more than 2^32 links (about 226 million nodes), "
        "beyond the 32-bit link keys");
  scratch_.assign(mask_.size(), 0);
  const bool membranes = std::any_of(specs_.begin(), specs_.end(), [](const ParticleSpec& s) {
    return s.kind == ParticleKind::Membrane;
  });
  if (lattice_.sheared[1] && membranes) inside_.assign(mask_.size(), 0);
  for (const auto& s : specs_) {
    any_solid_ = any_solid_ || s.kind == ParticleKind::Solid;
    if (s.kind == ParticleKind::Membrane && s.interior_tau != 0.0 && !(s.interior_tau > 0.5))
      throw std::invalid_argument(
          "membrane interior_tau must be > 1/2 (or 0 for the exterior tau)");
  }
}

std::span<const LinkCut> ParticleBoundary::cuts(std::size_t p) const {
  return state_[p].cuts;
}

BoundaryUpdate ParticleBoundary::update(FluidSolver& solver,
                                        const std::vector<SurfaceState>& surfaces) {
  if (surfaces.size() != specs_.size())
    throw std::invalid_argument("particle boundary: one surface per particle expected");
  for (const SurfaceState& s : surfaces)
    if (s.velocity.size() != s.xyz.size())
      throw std::invalid_argument("particle boundary: one velocity per surface node expected");
  const bool first = !initialised_;
  const std::ptrdiff_t n_particles = std::ptrdiff_t(specs_.size());
  using clock = std::chrono::steady_clock;
  auto mark = clock::now();
  const auto lap = [&](double& into) {
    const auto now = clock::now();
    into += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  // Particles are treated in parallel (each writes its own State; results are put together in
  // particle order, so they do not depend on the thread count).
  const bool parallel = n_particles > 1;

  // 1. Which nodes each surface encloses (the link finder puts node (i, j, k) at (i, j, k); the
  //    solver's frame has it at i + 1/2). Between Lees-Edwards faces a surface near a face is seen
  //    with its image beyond the other face (shear_images.hpp); without them `seen` is `surfaces`.
  std::vector<SurfaceState> seen(surfaces.size());
#pragma omp parallel for schedule(dynamic) if (parallel)
  for (std::ptrdiff_t p = 0; p < n_particles; ++p) {
    State& st = state_[std::size_t(p)];
    const SurfaceState& s = seen[std::size_t(p)] =
        st.images.seen(surfaces[std::size_t(p)], solver.time());
    st.shifted.resize(s.xyz.size());
    for (std::size_t k = 0; k < s.xyz.size(); ++k) st.shifted[k] = s.xyz[k] - 0.5;
    st.enclosed = enclosed_nodes(lattice_, SurfaceView{st.shifted, s.triangles});
  }
  const std::vector<std::pair<std::size_t, std::size_t>> close = close_pairs(seen);
  // Before anything changes: two particles enclosing one node overlap.
  for (const auto& [p, q] : close) {
    refuse_shared_nodes(p, q, state_[p].enclosed, state_[q].enclosed, solver.time());
    // A node that passes from one inside to the other in one update: the surfaces touch.
    refuse_shared_nodes(p, q, state_[p].enclosed, state_[q].inside, solver.time());
    refuse_shared_nodes(p, q, state_[p].inside, state_[q].enclosed, solver.time());
  }

  // 2. What changed since the last update: solid particles cover and uncover nodes (disjoint
  //    between particles, as just checked); membranes' nodes change side.
#pragma omp parallel for schedule(dynamic) if (parallel)
  for (std::ptrdiff_t p = 0; p < n_particles; ++p) {
    State& st = state_[std::size_t(p)];
    st.u = BoundaryUpdate{};
    st.gone.clear();
    st.added.clear();
    std::set_difference(st.inside.begin(), st.inside.end(), st.enclosed.begin(), st.enclosed.end(),
                        std::back_inserter(st.gone));
    std::set_difference(st.enclosed.begin(), st.enclosed.end(), st.inside.begin(), st.inside.end(),
                        std::back_inserter(st.added));
    if (specs_[std::size_t(p)].kind != ParticleKind::Solid) continue;
    for (std::int64_t k : st.added) {
      if (!first) {
        const auto x = coords(lattice_, k);
        st.u.mass_removed += solver.node_state(x[0], x[1], x[2]).rho;
      }
      mask_[std::size_t(k)] = 1;
    }
    for (std::int64_t k : st.gone) mask_[std::size_t(k)] = 0;
  }
  BoundaryUpdate u;
  for (std::size_t p = 0; p < specs_.size(); ++p) {
    State& st = state_[p];
    if (specs_[p].kind == ParticleKind::Solid) {
      mass_removed_ += st.u.mass_removed;
      u.mass_removed += st.u.mass_removed;
      if (!first) {
        u.covered += std::int64_t(st.added.size());
        u.uncovered += std::int64_t(st.gone.size());
      }
    } else {
      update_interior_tau(solver, p, first);
      if (!first) u.switched += std::int64_t(st.added.size() + st.gone.size());
      if (!inside_.empty()) {
        for (std::int64_t k : st.gone) inside_[std::size_t(k)] = 0;
        for (std::int64_t k : st.added) inside_[std::size_t(k)] = 1;
      }
    }
    std::swap(st.inside, st.enclosed);
  }

  lap(seconds_.enclose);

  // 3. Refill the nodes solid particles uncovered.
  if (!first)
    for (std::size_t p = 0; p < specs_.size(); ++p)
      if (specs_[p].kind == ParticleKind::Solid && !state_[p].gone.empty())
        refill(solver, p, seen[p], u);

  lap(seconds_.refill);

  // 4. The links of every surface, u_b interpolated at each crossing. First each surface's link
  //    list (LinkTracker), rebuilt where the surface has moved a skin, and the lists counted per
  //    lattice link (list_candidates), so that each link can be flagged as it is made where
  //    another surface's list holds its lattice link too (settle_close_links).
#pragma omp parallel for schedule(dynamic) if (parallel)
  for (std::ptrdiff_t p = 0; p < n_particles; ++p) {
    State& st = state_[std::size_t(p)];
    st.u.searches =
        st.tracker.refresh(lattice_, SurfaceView{st.shifted, seen[std::size_t(p)].triangles}) ? 1
                                                                                              : 0;
  }
  lap(seconds_.find);
  list_candidates();  // the shared links' bookkeeping: the settle stage's
  lap(seconds_.settle);
#pragma omp parallel for schedule(dynamic) if (parallel)
  for (std::ptrdiff_t p = 0; p < n_particles; ++p) find_links(std::size_t(p), seen[std::size_t(p)]);
  for (const State& st : state_) {
    u.unmatched += st.u.unmatched;
    u.grazing += st.u.grazing;
    u.searches += st.u.searches;
  }
  // A lattice link belongs to at most one surface, and (without a near-contact model) two
  // surfaces must stay a lattice spacing apart along every lattice line through a fluid node
  // between them. With the model, a link that grazes one surface on its way into another (gaps of
  // a fraction of a spacing) bounces back from the surface it meets first.
  lap(seconds_.find);
  u.shared = settle_close_links(close, solver.time());
  lap(seconds_.settle);

  // 5. Install them: link k of the solver's list is particle p's link k - offset(p).
  // The mass the links' moving-wall terms give the fluid per step, summed per particle (in
  // parallel) and then over particles in order.
  // (Each particle's rate was summed with its links in find_links, less the terms of the links
  // settling dropped.)
  std::vector<std::span<const MovingLink>> parts(specs_.size());
  std::size_t offset = 0;
  link_mass_rate_ = 0.0;
  for (std::size_t p = 0; p < specs_.size(); ++p) {
    State& st = state_[p];
    st.offset = offset;
    offset += st.links.size();
    parts[p] = st.links;
    link_mass_rate_ += st.mass_rate;
    crossed_face_ = crossed_face_ || st.crossed_face;
  }
  u.links = std::int64_t(offset);
  solver.set_moving_link_parts(parts);
  solver.set_node_mask(any_solid_ ? &mask_ : nullptr);
  if (!inside_.empty()) solver.set_membrane_inside(&inside_);
  initialised_ = true;
  lap(seconds_.install);
  return u;
}

double ParticleBoundary::correct_shear_face_mass(FluidSolver& solver, double mass, double initial) {
  if (!crossed_face_) return 0.0;
  crossed_face_ = false;
  std::int64_t fluid_nodes = 0;
  for (std::uint8_t m : mask_) fluid_nodes += m == 0 ? 1 : 0;
  const double missing = expected_mass(initial) - mass;
  if (fluid_nodes == 0 || missing == 0.0) return 0.0;
  solver.add_density(missing / double(fluid_nodes));
  mass_corrected_ += missing;
  return missing;
}

void ParticleBoundary::update_interior_tau(FluidSolver& solver, std::size_t p, bool first) {
  const double inner = specs_[p].interior_tau;
  if (inner == 0.0 || inner == fluid_.tau) return;
  const State& st = state_[p];
  if (!first) {
    solver.set_node_relaxation(st.added, inner);
    solver.set_node_relaxation(st.gone, fluid_.tau);
    return;
  }
  // Only the first membrane with an interior tau builds the field; later ones update their nodes.
  const bool earlier =
      std::any_of(specs_.begin(), specs_.begin() + std::ptrdiff_t(p), [&](const ParticleSpec& q) {
        return q.kind == ParticleKind::Membrane && q.interior_tau != 0.0 &&
               q.interior_tau != fluid_.tau;
      });
  if (earlier) {
    solver.set_node_relaxation(st.enclosed, inner);
    return;
  }
  std::vector<double> field(mask_.size(), fluid_.tau);
  for (std::int64_t k : st.enclosed) field[std::size_t(k)] = inner;
  solver.set_relaxation_field(field);
}

void ParticleBoundary::refill(FluidSolver& solver, std::size_t p, const SurfaceState& s,
                              BoundaryUpdate& u) {
  // Equilibrium at the mean density of the fluid neighbours that were fluid before (not refilled
  // now) and the nearest surface node's velocity.
  const std::vector<std::int64_t>& fresh = state_[p].gone;
  for (std::int64_t k : fresh) scratch_[std::size_t(k)] = 1;
  for (std::int64_t k : fresh) {
    double rho = 0.0;
    int count = 0;
    for (int i = 1; i < Q; ++i) {
      const std::int64_t nb = neighbour(lattice_, k, i);
      if (nb < 0 || mask_[std::size_t(nb)] != 0 || scratch_[std::size_t(nb)] != 0) continue;
      const auto x = coords(lattice_, nb);
      rho += solver.node_state(x[0], x[1], x[2]).rho;
      ++count;
    }
    rho = count > 0 ? rho / count : 1.0;
    const auto x = coords(lattice_, k);
    const std::array<double, 3> at{x[0] + 0.5, x[1] + 0.5, x[2] + 0.5};
    const std::size_t n = nearest_node(s, at);
    NodeState node;
    node.rho = rho;
    for (int a = 0; a < 3; ++a) node.u[a] = s.velocity[3 * n + a];
    solver.set_node_state(x[0], x[1], x[2], node);
    mass_added_ += rho;
    u.mass_added += rho;
  }
  for (std::int64_t k : fresh) scratch_[std::size_t(k)] = 0;
}

void ParticleBoundary::find_links(std::size_t p, const SurfaceState& s) {
  State& st = state_[p];
  const bool solid = specs_[p].kind == ParticleKind::Solid;
  // A solid needs only the links from outside: those entering its surface, which for an
  // outward-oriented mesh (positive enclosed volume) cross triangles from the front.
  LinkSide side = LinkSide::Both;
  if (solid) side = signed_volume(s) >= 0.0 ? LinkSide::Entering : LinkSide::Leaving;
  // The list was refreshed and counted in update(): find() tests it as it is.
  const std::vector<LinkCut>& found =
      st.tracker.find(lattice_, SurfaceView{st.shifted, s.triangles}, side);
  st.flagged.clear();
  const std::vector<std::int32_t>& reverse = st.tracker.reverse();
  const std::vector<std::int64_t>& far_node = st.tracker.far();
  st.cuts.clear();
  st.links.clear();
  st.judge_all.clear();
  // The crossing points (for load()) are found from these when asked.
  st.xyz.assign(s.xyz.begin(), s.xyz.end());
  st.triangles.assign(s.triangles.begin(), s.triangles.end());
  // Bounce-back conserves mass only if every kept link is consistent with the node flags: a
  // link's population must not also stream to the far node. Where the surface passes exactly
  // through a node (q = 1 seen from one end is q = 0 from the other, which the cast does not
  // report), the two ends disagree, so:
  //  * solid: keep a link from a fluid node if its far end is enclosed, or if the reverse link
  //    was found too (a link that crosses the surface twice);
  //  * membrane: keep every link and add its reverse where the cast missed it (same crossing
  //    point, q' = 1 - q), so each cut lattice link bounces back from both ends.
  std::vector<std::int32_t>& kept = st.kept;  // index in st.cuts of found[k]
  kept.assign(found.size(), -1);
  std::vector<LinkCut> reverses;  // membranes: reverse links the cast missed
  for (std::size_t k = 0; k < found.size(); ++k) {
    const LinkCut& cut = found[k];
    if (mask_[std::size_t(cut.node)] != 0) continue;
    const std::int64_t far = far_node[k];
    if (far == kAcrossShearedFace) {
      // The far end is in the image box, no node of this one: the link's start decides alone
      // (its bounce-back needs nothing else). The node across the face has its own link to the
      // image's crossing, found from the other side.
      kept[k] = std::int32_t(st.cuts.size());
      add_link(st, s, cut);
      continue;
    }
    if (far < 0) continue;
    if (solid) {
      if (mask_[std::size_t(far)] == 0 && reverse[k] < 0) continue;
    } else if (mask_[std::size_t(far)] == 0 && reverse[k] < 0) {
      reverses.push_back(
          LinkCut{far, opposite(cut.dir), cut.triangle, 1.0 - cut.q, cut.b1, cut.b2});
    }
    kept[k] = std::int32_t(st.cuts.size());
    add_link(st, s, cut);
  }
  if (!solid) {
    // A lattice link that crosses the membrane twice (a grazing link: both ends on one side, the
    // crossing nearest each end a different point, q + q' < 1) bounces back at both ends. The
    // moving-wall terms -6 w rho0 c.u_b of its two ends cancel only if both use one u_b; a
    // deforming membrane has different velocities at the two crossings, and the difference
    // would create or destroy fluid mass (rigid motion gives c.(u2 - u1) = 0 exactly). Both ends
    // take the mean of the two crossings' velocities, so the fluid mass is conserved. (An added
    // reverse sees one crossing from both ends, q + q' = 1: never grazing.)
    for (std::size_t k = 0; k < found.size(); ++k) {
      if (kept[k] < 0 || reverse[k] < 0 || far_node[k] < found[k].node) continue;
      const std::int32_t other = kept[std::size_t(reverse[k])];
      if (other < 0) continue;
      if (found[k].q + found[std::size_t(reverse[k])].q >= 1.0 - 1e-12) continue;
      MovingLink& la = st.links[std::size_t(kept[k])];
      MovingLink& lb = st.links[std::size_t(other)];
      for (int d = 0; d < 3; ++d) la.ub[d] = lb.ub[d] = 0.5 * (la.ub[d] + lb.ub[d]);
      ++st.u.grazing;
    }
  }
  const std::size_t from_cast = st.cuts.size();
  for (const LinkCut& cut : reverses) add_link(st, s, cut);
  if (solid) add_unmatched_links(p, s, found);
  if (st.cuts.size() > from_cast) {
    sort_links(st);
    for (Flag& f : st.flagged)  // their links moved
      f.index =
          std::size_t(std::lower_bound(st.cuts.begin(), st.cuts.end(), f,
                                       [](const LinkCut& l, const Flag& g) {
                                         return l.node != g.node ? l.node < g.node : l.dir < g.dir;
                                       }) -
                      st.cuts.begin());
  }
  link_mass_rate(st);  // while its links are in cache
  // An image's triangle is the real surface's (the first copy of `s`): the solid spreads the
  // force there, and crossing_point() finds the crossing on the particle itself.
  if (st.images.copies() > 1) {
    const std::int32_t real = std::int32_t(s.triangles.size() / 3) / st.images.copies();
    for (LinkCut& cut : st.cuts) cut.triangle %= real;
  }
}

// A link through a Lees-Edwards face is booked as none: its two ends are different crossings (the
// image is displaced by Delta) seen in frames U apart, whose moving-wall terms do not cancel as a
// crossing's two links do elsewhere, while the faces' Galilean transform of the populations that
// do cross makes up for them (measured: summing them put the books 0.2 % off the fluid's mass in
// 3000 steps of a capsule across the face, leaving them out 3e-6).
double ParticleBoundary::mass_term(const MovingLink& l) const {
  return through_shear_face(l) ? 0.0 : moving_wall_mass(l);
}

void ParticleBoundary::link_mass_rate(State& st) const {
  st.mass_rate = 0.0;
  st.crossed_face = false;
  for (const MovingLink& l : st.links)
    if (through_shear_face(l))
      st.crossed_face = true;
    else
      st.mass_rate += moving_wall_mass(l);
}

bool ParticleBoundary::through_shear_face(const MovingLink& l) const {
  if (!lattice_.sheared[1]) return false;
  const int y = int((l.node / lattice_.nx) % lattice_.ny);
  return (y == lattice_.ny - 1 && c[l.dir][1] == 1) || (y == 0 && c[l.dir][1] == -1);
}

void ParticleBoundary::add_link(State& st, const SurfaceState& s, const LinkCut& cut) const {
  const std::int32_t* t = &s.triangles[3 * std::size_t(cut.triangle)];
  const double b[3] = {1.0 - cut.b1 - cut.b2, cut.b1, cut.b2};
  MovingLink l;
  l.node = cut.node;
  l.dir = cut.dir;
  for (int v = 0; v < 3; ++v)
    for (int a = 0; a < 3; ++a) l.ub[a] += b[v] * s.velocity[3 * std::size_t(t[v]) + a];
  st.cuts.push_back(cut);
  st.links.push_back(l);
  if (!twice_.empty() && shared_candidate(cut))
    st.flagged.push_back({cut.node, st.cuts.size() - 1, cut.dir, cut.q});
}

bool ParticleBoundary::shared_candidate(const LinkCut& cut) const {
  const std::size_t node = std::size_t(cut.node);
  return (twice_[node] >> cut.dir & 1u) != 0 ||
         (!once_.empty() && (once_[node] >> opposite(cut.dir) & 1u) != 0);
}

std::array<double, 3> ParticleBoundary::crossing_point(const State& st, const LinkCut& cut) {
  const std::int32_t* t = &st.triangles[3 * std::size_t(cut.triangle)];
  const double b[3] = {1.0 - cut.b1 - cut.b2, cut.b1, cut.b2};
  std::array<double, 3> point{0.0, 0.0, 0.0};
  for (int v = 0; v < 3; ++v)
    for (int a = 0; a < 3; ++a) point[a] += b[v] * st.xyz[3 * std::size_t(t[v]) + a];
  return point;
}

void ParticleBoundary::add_unmatched_links(std::size_t p, const SurfaceState& s,
                                           const std::vector<LinkCut>& found) {
  // Every fluid node next to an enclosed node must have its link: a ray through a vertex or
  // edge exactly may escape the cast while the parity rule counts it. Such a link gets the
  // nearest triangle (by centroid), crossed at its centroid, halfway along.
  // Checked around the enclosed nodes the found links reach (the surface's shell): a node
  // none of whose links was found would need every ray around it to miss, which a closed
  // surface does not allow.
  State& st = state_[p];
  const auto by_key = [](const LinkCut& a, const LinkCut& b) {
    return a.node != b.node ? a.node < b.node : a.dir < b.dir;
  };
  std::vector<std::int64_t> shell;
  for (const LinkCut& cut : found) {
    const std::int64_t far = neighbour(lattice_, cut.node, cut.dir);
    if (far >= 0 && mask_[std::size_t(far)] != 0 && mask_[std::size_t(cut.node)] == 0)
      shell.push_back(far);
  }
  std::sort(shell.begin(), shell.end());
  shell.erase(std::unique(shell.begin(), shell.end()), shell.end());
  for (std::int64_t k : shell)
    for (int i = 1; i < Q; ++i) {
      const std::int64_t r = neighbour(lattice_, k, opposite(i));  // k = r + c_i
      if (r < 0 || mask_[std::size_t(r)] != 0) continue;
      if (std::binary_search(found.begin(), found.end(), LinkCut{r, i, 0, 0.0, 0.0, 0.0}, by_key))
        continue;
      const auto x = coords(lattice_, r);
      const std::array<double, 3> mid{x[0] + 0.5 + 0.5 * c[i][0], x[1] + 0.5 + 0.5 * c[i][1],
                                      x[2] + 0.5 + 0.5 * c[i][2]};
      std::int32_t best = 0;
      double d2 = std::numeric_limits<double>::max();
      for (std::size_t t = 0; t < s.triangles.size() / 3; ++t) {
        double d = 0.0;
        for (int a = 0; a < 3; ++a) {
          double m = 0.0;
          for (int v = 0; v < 3; ++v) m += s.xyz[3 * std::size_t(s.triangles[3 * t + v]) + a] / 3.0;
          d += (m - mid[a]) * (m - mid[a]);
        }
        if (d < d2) {
          d2 = d;
          best = std::int32_t(t);
        }
      }
      add_link(st, s, LinkCut{r, i, best, 0.5, 1.0 / 3.0, 1.0 / 3.0});
      st.judge_all.push_back(r);
      ++st.u.unmatched;
    }
}

void ParticleBoundary::sort_links(State& st) {
  // Keep the particle's links sorted by (node, dir) like the cast's (added links broke it).
  std::vector<std::size_t> order(st.cuts.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const LinkCut &l = st.cuts[a], &r = st.cuts[b];
    return l.node != r.node ? l.node < r.node : l.dir < r.dir;
  });
  std::vector<LinkCut> c2;
  std::vector<MovingLink> l2;
  c2.reserve(order.size());
  l2.reserve(order.size());
  for (std::size_t k : order) {
    c2.push_back(st.cuts[k]);
    l2.push_back(st.links[k]);
  }
  st.cuts = std::move(c2);
  st.links = std::move(l2);
}

std::array<double, 3> link_force(int dir, double momentum, double scale) {
  return {scale * c[dir][0] * momentum, scale * c[dir][1] * momentum, scale * c[dir][2] * momentum};
}

std::vector<std::pair<std::size_t, std::size_t>> ParticleBoundary::close_pairs(
    const std::vector<SurfaceState>& surfaces) const {
  // Bounding boxes grown by one link length (sqrt 2: the D3Q19 diagonal); on a periodic axis the
  // boxes are compared with their images one box length away.
  struct Box {
    double lo[3], hi[3];
  };
  std::vector<Box> box(surfaces.size());
  for (std::size_t p = 0; p < surfaces.size(); ++p) {
    for (int a = 0; a < 3; ++a) {
      box[p].lo[a] = std::numeric_limits<double>::max();
      box[p].hi[a] = -box[p].lo[a];
    }
    for (std::size_t i = 0; i < surfaces[p].xyz.size() / 3; ++i)
      for (int a = 0; a < 3; ++a) {
        box[p].lo[a] =
            std::min(box[p].lo[a], surfaces[p].xyz[3 * i + std::size_t(a)] - std::sqrt(2.0));
        box[p].hi[a] =
            std::max(box[p].hi[a], surfaces[p].xyz[3 * i + std::size_t(a)] + std::sqrt(2.0));
      }
  }
  const int n[3] = {lattice_.nx, lattice_.ny, lattice_.nz};
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t p = 0; p < box.size(); ++p)
    for (std::size_t q = p + 1; q < box.size(); ++q) {
      bool overlap = true;
      for (int a = 0; a < 3 && overlap; ++a) {
        bool axis = false;
        for (int image = -1; image <= 1; ++image) {
          if (image != 0 && !lattice_.periodic[std::size_t(a)]) continue;
          const double shift = double(image) * n[a];
          axis = axis ||
                 (box[p].lo[a] <= box[q].hi[a] + shift && box[q].lo[a] + shift <= box[p].hi[a]);
        }
        overlap = axis;
      }
      if (overlap) pairs.emplace_back(p, q);
    }
  return pairs;
}

void ParticleBoundary::list_candidates() {
  const std::ptrdiff_t n = std::ptrdiff_t(state_.size());
  if (n < 2) return;
  if (listed_.empty()) {
    listed_.assign(mask_.size() * std::size_t(Q), 0);
    twice_.assign(mask_.size(), 0);
    if (!allow_close_) once_.assign(mask_.size(), 0);  // the link-wise gap is judged
  }
  // The counts first, then the bits of the lattice links whose counts changed (once every
  // rebuilt list is counted).
#pragma omp parallel for schedule(dynamic)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    State& st = state_[std::size_t(p)];
    st.relisted = st.tracker.rebuilds() != st.listed_at;
    if (!st.relisted) continue;
    // Two lists hold a lattice link only where two surfaces come within a skin of one segment:
    // the counts stay small (one byte).
    for (std::uint32_t key : st.listed)
      std::atomic_ref<std::uint8_t>(listed_[key]).fetch_sub(1, std::memory_order_relaxed);
    std::swap(st.listed, st.replaced);
    st.listed.clear();
    for (const LinkTracker::Link& l : st.tracker.candidate_links()) {
      const std::uint32_t key = std::uint32_t(l.node * Q + l.dir);
      st.listed.push_back(key);
      std::atomic_ref<std::uint8_t>(listed_[key]).fetch_add(1, std::memory_order_relaxed);
    }
    st.listed_at = st.tracker.rebuilds();
  }
  const auto set_bits = [&](std::uint32_t key) {
    const std::size_t node = key / Q;
    const std::uint32_t bit = 1u << (key % Q);
    const std::uint8_t count = listed_[key];
    std::atomic_ref<std::uint32_t> two(twice_[node]);
    if (count >= 2)
      two.fetch_or(bit, std::memory_order_relaxed);
    else
      two.fetch_and(~bit, std::memory_order_relaxed);
    if (once_.empty()) return;
    std::atomic_ref<std::uint32_t> one(once_[node]);
    if (count >= 1)
      one.fetch_or(bit, std::memory_order_relaxed);
    else
      one.fetch_and(~bit, std::memory_order_relaxed);
  };
#pragma omp parallel for schedule(dynamic)
  for (std::ptrdiff_t p = 0; p < n; ++p) {
    State& st = state_[std::size_t(p)];
    if (!st.relisted) continue;
    for (std::uint32_t key : st.replaced) set_bits(key);
    for (std::uint32_t key : st.listed) set_bits(key);
    st.replaced.clear();
  }
}

std::int64_t ParticleBoundary::settle_close_links(
    const std::vector<std::pair<std::size_t, std::size_t>>& close, long step) {
  if (close.empty()) return 0;
  const std::size_t n = specs_.size();
  std::vector<std::vector<std::size_t>> near(n);
  for (const auto& [p, q] : close) {
    near[p].push_back(q);
    near[q].push_back(p);
  }
  std::vector<std::size_t> involved;
  for (std::size_t p = 0; p < n; ++p)
    if (!near[p].empty()) involved.push_back(p);
  // Links of two particles can meet only where both surfaces' link lists (LinkTracker) hold the
  // same (node, direction): listed_ counts, per lattice link, the lists that hold it
  // (list_candidates, before the links are made), and a link whose lattice link two lists hold
  // was flagged as it was made (add_link: shared_candidate). Both links of a pair that meets are
  // flagged, so judging the flagged links node by node compares every pair of links that can
  // meet, for any thread count; at the nodes of judge_all (a solid's links no list holds) every
  // link is judged.
  struct At {
    std::int64_t node;
    std::size_t particle, index;
    int dir;
    double q;
  };
  std::vector<At> all;
  for (std::size_t p : involved) {
    const State& st = state_[p];
    for (const Flag& f : st.flagged) all.push_back({f.node, p, f.index, f.dir, f.q});
    std::vector<std::int64_t> nodes = st.judge_all;
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (std::int64_t r : nodes) {
      const auto gather = [&](std::size_t o) {
        const std::vector<LinkCut>& cuts = state_[o].cuts;
        auto it =
            std::lower_bound(cuts.begin(), cuts.end(), r,
                             [](const LinkCut& l, std::int64_t node) { return l.node < node; });
        for (; it != cuts.end() && it->node == r; ++it)
          all.push_back({r, o, std::size_t(it - cuts.begin()), it->dir, it->q});
      };
      // Every particle with links at r is close to p (both boxes, grown by a link length, hold r).
      gather(p);
      for (std::size_t o : near[p]) gather(o);
    }
  }
  if (all.empty()) return 0;
  std::sort(all.begin(), all.end(), [](const At& a, const At& b) {
    if (a.node != b.node) return a.node < b.node;
    if (a.dir != b.dir) return a.dir < b.dir;
    return a.particle != b.particle ? a.particle < b.particle : a.index < b.index;
  });
  all.erase(std::unique(all.begin(), all.end(),
                        [](const At& a, const At& b) {
                          return a.node == b.node && a.particle == b.particle && a.index == b.index;
                        }),
            all.end());
  std::vector<std::vector<std::size_t>> drop(n);
  std::int64_t dropped = 0;
  for (std::size_t first = 0, last = 0; first < all.size(); first = last) {
    const std::int64_t r = all[first].node;
    for (last = first; last < all.size() && all[last].node == r; ++last) {
    }
    const std::span<const At> at(all.data() + first, last - first);
    for (std::size_t a = 0; a < at.size(); ++a)
      for (std::size_t b = a + 1; b < at.size(); ++b) {
        if (at[a].particle == at[b].particle) continue;
        const std::size_t lo = std::min(at[a].particle, at[b].particle),
                          hi = std::max(at[a].particle, at[b].particle);
        if (at[a].dir == at[b].dir) {
          if (!allow_close_)
            stop_too_close(lo, hi, r, at[a].dir, step,
                           "both surfaces cut the same lattice link (they would bounce back one "
                           "population twice)");
          // The crossing nearer the node keeps the link (on a tie, the lower particle).
          const At& far_one = at[b].q < at[a].q ? at[a] : at[b];
          drop[far_one.particle].push_back(far_one.index);
          ++dropped;
        } else if (at[a].dir == opposite(at[b].dir) && !allow_close_) {
          // Node r lies between the two surfaces on this lattice line: the link-wise gap.
          const int d = at[a].dir;
          const double length =
              std::sqrt(double(c[d][0] * c[d][0] + c[d][1] * c[d][1] + c[d][2] * c[d][2]));
          const double gap = (at[a].q + at[b].q) * length;
          if (gap < 1.0)
            stop_too_close(lo, hi, r, at[b].dir, step,
                           "the surfaces are " + std::to_string(gap) + " lattice units apart");
        }
      }
  }
  for (std::size_t p = 0; p < n; ++p) {
    if (drop[p].empty()) continue;
    std::sort(drop[p].begin(), drop[p].end());
    drop[p].erase(std::unique(drop[p].begin(), drop[p].end()), drop[p].end());
    State& st = state_[p];
    std::size_t w = 0, d = 0;
    for (std::size_t k = 0; k < st.cuts.size(); ++k) {
      if (d < drop[p].size() && drop[p][d] == k) {
        ++d;
        st.mass_rate -= mass_term(st.links[k]);  // no longer its link (a few per particle)
        continue;
      }
      st.cuts[w] = st.cuts[k];
      st.links[w] = st.links[k];
      ++w;
    }
    st.cuts.resize(w);
    st.links.resize(w);
  }
  return dropped;
}

void ParticleBoundary::stop_too_close(std::size_t p, std::size_t q, std::int64_t node, int dir,
                                      long step, const std::string& what) const {
  const auto x = coords(lattice_, node);
  throw coupling::NumericalInstability(
      "particles too close", step, "particles " + std::to_string(p) + " and " + std::to_string(q),
      what + " at node (" + std::to_string(x[0]) + "," + std::to_string(x[1]) + "," +
          std::to_string(x[2]) + ") along direction " + std::to_string(dir) +
          "; without the near-contact model ([contact] enabled = true, paper 2.5) particle "
          "surfaces must stay a lattice spacing apart: place them further apart, slow the flow "
          "or enable [contact]");
}

void ParticleBoundary::refuse_shared_nodes(std::size_t p, std::size_t q,
                                           const std::vector<std::int64_t>& a,
                                           const std::vector<std::int64_t>& b, long step) const {
  if (a.empty() || b.empty() || a.back() < b.front() || b.back() < a.front()) return;
  // Only the stretch of each sorted list within the other's range can meet (nodes are numbered x
  // fastest, so surfaces apart in z share little of it).
  const std::int64_t lo = std::max(a.front(), b.front()), hi = std::min(a.back(), b.back());
  const auto a0 = std::lower_bound(a.begin(), a.end(), lo), a1 = std::upper_bound(a0, a.end(), hi);
  const auto b0 = std::lower_bound(b.begin(), b.end(), lo), b1 = std::upper_bound(b0, b.end(), hi);
  std::vector<std::int64_t> both;
  std::set_intersection(a0, a1, b0, b1, std::back_inserter(both));
  if (both.empty()) return;
  const auto x = coords(lattice_, both.front());
  throw coupling::NumericalInstability(
      "particle overlap", step, "particles " + std::to_string(p) + " and " + std::to_string(q),
      "their surfaces enclose " + std::to_string(both.size()) +
          " lattice node(s) in common, e.g. node (" + std::to_string(x[0]) + "," +
          std::to_string(x[1]) + "," + std::to_string(x[2]) +
          "): the particles overlap; without the near-contact model ([contact] enabled = true, "
          "paper 2.5) particles must stay more than a lattice spacing apart, and with it this "
          "means "
          "the model did not hold them apart: place them further apart or slow the flow");
}

ParticleLoad ParticleBoundary::load(const FluidSolver& solver, std::size_t p,
                                    const std::array<double, 3>& about) const {
  const double* m = solver.link_momentum().data() + state_[p].offset;
  const State& st = state_[p];
  ParticleLoad load;
  for (std::size_t k = 0; k < st.cuts.size(); ++k) {
    const std::array<double, 3> f = link_force(st.cuts[k].dir, m[k]);
    const std::array<double, 3> point = crossing_point(st, st.cuts[k]);
    const double r[3] = {point[0] - about[0], point[1] - about[1], point[2] - about[2]};
    for (int a = 0; a < 3; ++a) load.force[a] += f[a];
    const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (len > 0.0) load.normal += (f[0] * r[0] + f[1] * r[1] + f[2] * r[2]) / len;
    load.torque[0] += r[1] * f[2] - r[2] * f[1];
    load.torque[1] += r[2] * f[0] - r[0] * f[2];
    load.torque[2] += r[0] * f[1] - r[1] * f[0];
  }
  load.links = std::int64_t(st.cuts.size());
  return load;
}

void ParticleBoundary::accumulate_link_forces(const FluidSolver& solver, std::size_t p,
                                              double scale, std::span<std::array<double, 3>> acc,
                                              bool first) const {
  const double* m = solver.link_momentum().data() + state_[p].offset;
  const std::vector<LinkCut>& cuts = state_[p].cuts;
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const std::array<double, 3> f = link_force(cuts[k].dir, m[k], scale);
    auto& a = acc[k];
    // 0 + f, not f: the same sum as accumulating into zeros (a -0 force stays +0).
    for (int d = 0; d < 3; ++d) a[d] = (first ? 0.0 : a[d]) + f[std::size_t(d)];
  }
}

void ParticleBoundary::append_links(const FluidSolver& solver, std::size_t p,
                                    std::uint32_t particle, double scale,
                                    std::vector<coupling::protocol::Link>& out) const {
  const double* m = solver.link_momentum().data() + state_[p].offset;
  const std::vector<LinkCut>& cuts = state_[p].cuts;
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const LinkCut& cut = cuts[k];
    coupling::protocol::Link l{};
    l.particle = particle;
    l.triangle = std::uint32_t(cut.triangle);
    l.bary[0] = cut.b1;
    l.bary[1] = cut.b2;
    const std::array<double, 3> f = link_force(cut.dir, m[k], scale);
    for (int d = 0; d < 3; ++d) l.force[d] = f[std::size_t(d)];
    out.push_back(l);
  }
}

void ParticleBoundary::nodal_forces(const FluidSolver& solver, std::size_t p, const SurfaceState& s,
                                    Spreading how, double sigma_f, std::vector<double>& out) const {
  std::vector<coupling::protocol::Link> links;
  links.reserve(state_[p].cuts.size());
  append_links(solver, p, std::uint32_t(p), 1.0, links);
  out.assign(s.xyz.size(), 0.0);
  coupling::protocol::spread_links(links, {s.xyz, s.triangles}, how, sigma_f, out);
}

}  // namespace lbfea::fluid

namespace lbfea::fluid {

namespace {
struct Books {
  double added, removed, link_rate, links, initialised, corrected,
      crossed;  // no padding: the bytes are all set
};
}  // namespace

void ParticleBoundary::save(coupling::checkpoint::State& out) const {
  // The links are not saved: the next update finds them again from the surfaces before any use
  // (they are half of a dense suspension's checkpoint).
  for (std::size_t p = 0; p < state_.size(); ++p)
    out.array("fluid.boundary." + std::to_string(p) + ".inside", state_[p].inside);
  out.array("fluid.boundary.mask", mask_);
  out.value("fluid.boundary.books",
            Books{mass_added_, mass_removed_, link_mass_rate_, mass_links_,
                  initialised_ ? 1.0 : 0.0, mass_corrected_, crossed_face_ ? 1.0 : 0.0});
}

void ParticleBoundary::restore(const coupling::checkpoint::Saved& in) {
  for (std::size_t p = 0; p < state_.size(); ++p)
    state_[p].inside = in.array<std::int64_t>("fluid.boundary." + std::to_string(p) + ".inside");
  in.into("fluid.boundary.mask", mask_.data(), mask_.size());
  const Books b = in.value<Books>("fluid.boundary.books");
  mass_added_ = b.added;
  mass_removed_ = b.removed;
  link_mass_rate_ = b.link_rate;
  mass_links_ = b.links;
  initialised_ = b.initialised != 0.0;
  if (!inside_.empty()) {  // the membranes' insides, from the restored lists
    std::fill(inside_.begin(), inside_.end(), 0);
    for (std::size_t p = 0; p < state_.size(); ++p)
      if (specs_[p].kind == ParticleKind::Membrane)
        for (std::int64_t k : state_[p].inside) inside_[std::size_t(k)] = 1;
  }
  mass_corrected_ = b.corrected;
  crossed_face_ = b.crossed != 0.0;
}

}  // namespace lbfea::fluid
