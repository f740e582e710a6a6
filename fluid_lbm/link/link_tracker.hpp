// The cut links of one moving surface, step after step, without searching the lattice again
// (issue 14): a Verlet list of candidate (triangle, lattice segment) pairs.
//
// A surface moves a few hundredths of a lattice spacing per step, so most cut links of step t are
// the cut links of step t + 1 with a new crossing. The tracker keeps, per triangle and lattice-line
// family, every lattice segment that passes within a skin `delta` of the triangle as it was when
// the list was built (the reference surface). While no surface node has moved `delta` or more from
// its reference position, every point of every triangle (a convex combination of its nodes) has
// moved less than `delta`, so a segment outside the list is still more than zero away from the
// triangle: it cannot cross it. Each step then tests only the listed pairs, with the same
// Moller-Trumbore arithmetic and the same pruning as find_cut_links (link/detail/crossing.hpp), and
// keeps the nearest crossing of each link (ties: the lowest triangle) in a table sorted by (node,
// direction), so the answer is find_cut_links's, bit for bit, with no search and no sort. A node
// that moved `delta` rebuilds the list from the current surface (a search with the skin: a little
// dearer than find_cut_links), as does a change of triangles or lattice.
//
// Cost per step: one test per listed pair (about 0.9 per link at delta = 0.05 and 2 at 0.15, on a
// sphere meshed like l_FEA = 2) and two passes over the link table; a rebuild (some 15 steps'
// worth) every delta / (surface speed) steps, which the adaptive skin keeps near kStepsPerList.
#pragma once

#include <cstdint>
#include <vector>

#include "fluid_lbm/link/link_finder.hpp"

namespace lbfea::fluid {

class LinkTracker {
 public:
  /// `skin`: the first list's skin (lattice spacings). Adaptive: each rebuild sets the skin so that
  /// the list would last about kStepsPerList steps at the speed the surface moved since the last
  /// one (within [kMinSkin, kMaxSkin]): a slow surface gets a thin skin (fewer candidates per
  /// step), a fast one a thick skin (fewer rebuilds).
  explicit LinkTracker(double skin = 0.05, bool adaptive = true);

  static constexpr double kMinSkin = 0.02, kMaxSkin = 0.3;
  static constexpr int kStepsPerList = 25;

  /// The links find_cut_links(lattice, surface, side) returns, bit for bit (sorted by (node, dir),
  /// each once, its nearest crossing). The surface keeps its triangles between calls (a change
  /// rebuilds).
  const std::vector<LinkCut>& find(const LatticeExtent& lattice, const SurfaceView& surface,
                                   LinkSide side);
  /// For each link of the last find(): the index (in that result) of the reverse link, the link
  /// from its far node back along the opposite direction; -1 when that one is not cut.
  const std::vector<std::int32_t>& reverse() const { return reverse_; }
  /// For each link of the last find(): its far node (wrapped), kAcrossShearedFace beyond a
  /// Lees-Edwards face.
  const std::vector<std::int64_t>& far() const { return far_; }

  std::int64_t rebuilds() const { return rebuilds_; }
  /// Rebuilds the list now if find() on this surface would (a node moved the skin, or a new mesh
  /// or lattice), so that candidate_links() is the list find() will test; true if it did.
  bool refresh(const LatticeExtent& lattice, const SurfaceView& surface);

  /// A (node, direction) some listed segment may cut, sorted by (node, direction); its reverse
  /// link (the other end of the same segment, an index in this list, -1 when not in the box) and
  /// far node.
  struct Link {
    std::int64_t node, far;
    std::int32_t dir, reverse;
  };
  /// Every link the current list can report (a superset of each find() until the next rebuild,
  /// which rebuilds() counts; refresh() first gives the list of the next find()): a link another
  /// surface's list lacks cannot be cut by both.
  const std::vector<Link>& candidate_links() const { return links_; }

 private:
  void rebuild(const LatticeExtent& lattice, const SurfaceView& surface);
  bool still_valid(const LatticeExtent& lattice, const SurfaceView& surface) const;

  /// A run of candidates of one (triangle, family), tested with one FamilyTest.
  struct Group {
    std::int32_t triangle;
    std::int32_t family;
    std::uint32_t begin, end;
  };
  /// A lattice segment [p, p + e_family] near the group's triangle, and the links (indices in
  /// links_) its forward and reverse crossings would be.
  struct Candidate {
    std::int32_t x, y, z;
    std::int32_t forward, reverse;
  };
  /// This step's nearest crossing of a link (q > 1: none).
  struct Best {
    double q, b1, b2;
    std::int32_t triangle;
  };

  double skin_;
  bool adaptive_;
  std::int64_t rebuilds_ = 0;
  std::int64_t steps_ = 0;  ///< find() calls since the last rebuild
  LatticeExtent lattice_{};
  std::vector<double> reference_;  ///< node coordinates the list was built from
  std::vector<std::int32_t> triangles_;
  std::vector<Group> groups_;
  std::vector<Candidate> cand_;
  std::vector<Link> links_;
  std::vector<Best> best_;
  std::vector<std::int32_t> out_index_;  ///< per link: its index in out_ this step, or -1
  std::vector<LinkCut> out_;
  std::vector<std::int32_t> out_link_, reverse_;
  std::vector<std::int64_t> far_;
};

}  // namespace lbfea::fluid
