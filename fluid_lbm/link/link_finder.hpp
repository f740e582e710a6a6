// Lattice links cut by a triangulated particle surface (paper section 2.3), and which lattice nodes
// a closed surface encloses.
//
// A link joins node r and its neighbour r + e_i (one of the 18 non-rest D3Q19 directions). It is
// cut when the segment [r, r + e_i] crosses a surface triangle; the cut is described by the
// fraction q in (0, 1] along the link and the barycentric coordinates of the crossing point in
// the triangle, so that boundary velocities (eq. 2.14) and link forces (eq. 2.13, distributed by
// eq. 2.15 or linearly) can be interpolated to and from the triangle's nodes.
//
// The search is driven by the triangles, not by the lattice: each triangle tests, per lattice-line
// family (a direction and its opposite, one test giving both links of a cut lattice link), only
// the segments that can reach its bounding box and its plane, so the cost grows with surface
// area, not with the domain. Segment-triangle tests use Moller & Trumbore (1997) with inclusive
// edges; a link that crosses two triangles (through a shared edge or vertex, or a fold) keeps its
// nearest crossing. Periodic axes wrap node indices, so a surface may straddle a periodic face
// (its coordinates must then be unwrapped: contiguous, possibly outside [0, n)).
//
// Inside/outside: `mark_enclosed` casts one ray per lattice line along +x and counts crossings
// with the rasterisation "top-left" fill rule in the (y, z) projection, so a ray through a shared
// edge or vertex is counted exactly once and parity is exact for a closed, consistently meshed
// surface. (link_finder.cpp is compiled without FMA contraction, see fluid_lbm/CMakeLists.txt:
// a fused multiply-add would break the exact antisymmetry the rule relies on.)
//
// Units: lattice units; nodes sit at integer coordinates (x, y, z), x fastest in the node index.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace lbfea::fluid {

/// The lattice the links live on: sizes and which axes wrap.
struct LatticeExtent {
  int nx = 0, ny = 0, nz = 0;
  std::array<bool, 3> periodic{true, true, true};
  /// Per non-periodic axis: its faces are Lees-Edwards faces (boundary/lees_edwards.hpp). A link
  /// from a node of the lattice may then end beyond the face, in the displaced image box, where
  /// its far end is no node: it is kept (the bounce-back needs only its start; the solver's far
  /// slot is a ghost), with far node kAcrossShearedFace. A link that starts beyond the face is
  /// none of this box's. Without sheared axes a link needs both ends on the lattice.
  std::array<bool, 3> sheared{false, false, false};
  std::int64_t index(int x, int y, int z) const {
    return x + static_cast<std::int64_t>(nx) * (y + static_cast<std::int64_t>(ny) * z);
  }
};

/// A triangulated surface: node coordinates (x0 y0 z0 x1 ...) and triangles (three node ids each).
struct SurfaceView {
  std::span<const double> xyz;
  std::span<const std::int32_t> triangles;
  std::size_t triangle_count() const { return triangles.size() / 3; }
};

/// The far node of a link that leaves the lattice through a Lees-Edwards face.
inline constexpr std::int64_t kAcrossShearedFace = -2;

/// One cut link: from `node` along D3Q19 direction `dir` (1..18, d3q19::c's ordering), crossing
/// `triangle` at node + q e_dir, at barycentric (1 - b1 - b2, b1, b2) of the triangle's nodes.
struct LinkCut {
  std::int64_t node = 0;
  std::int32_t dir = 0;
  std::int32_t triangle = 0;
  double q = 0;
  double b1 = 0, b2 = 0;
};

/// Which crossings count: all, or only those entering a triangle from its front, the side its
/// normal (b - a) x (c - a) points to (for an outward-oriented closed surface: links from outside
/// nodes into the particle, all a solid particle needs, at half the cost), or only those leaving.
enum class LinkSide { Both, Entering, Leaving };

/// All cut links of one surface, each (node, dir) once, sorted by (node, dir).
std::vector<LinkCut> find_cut_links(const LatticeExtent& lattice, const SurfaceView& surface,
                                    LinkSide side = LinkSide::Both);

/// Sets flags[node] = value for every lattice node strictly enclosed by the closed surface
/// (flags has one entry per node; others are left unchanged). Returns the number of nodes marked.
std::int64_t mark_enclosed(const LatticeExtent& lattice, const SurfaceView& surface,
                           std::vector<std::uint8_t>& flags, std::uint8_t value);

/// The lattice nodes strictly enclosed by the closed surface (the ones mark_enclosed marks),
/// sorted, each once. Needs no flag array, so surfaces can be treated in parallel.
std::vector<std::int64_t> enclosed_nodes(const LatticeExtent& lattice, const SurfaceView& surface);

}  // namespace lbfea::fluid
