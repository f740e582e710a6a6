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
// picks the nearest crossing of each link from a slot table kept sorted by (node, direction), so
// the answer is find_cut_links's, bit for bit, with no search and no sort. A node that moved
// `delta` rebuilds the list from the current surface (a search with the skin: a little dearer than
// find_cut_links), as does a change of triangles or lattice.
//
// Cost per step: one test per listed pair (about 1.5 to 2 per link at delta = 0.15 and l_FEA = 2)
// and one pass over the slots; rebuilds every delta / (surface speed) steps.
#pragma once

#include <cstdint>
#include <vector>

#include "fluid_lbm/link/link_finder.hpp"

namespace lbfea::fluid {

class LinkTracker {
 public:
  explicit LinkTracker(double skin = 0.15);

  /// The links find_cut_links(lattice, surface, side) returns, bit for bit (sorted by (node, dir),
  /// each once, its nearest crossing). The surface keeps its triangles between calls (a change
  /// rebuilds).
  const std::vector<LinkCut>& find(const LatticeExtent& lattice, const SurfaceView& surface,
                                   LinkSide side);
  /// For each link of the last find(): the index (in that result) of the reverse link, the link
  /// from its far node back along the opposite direction; -1 when that one is not cut.
  const std::vector<std::int32_t>& reverse() const { return reverse_; }

  std::int64_t rebuilds() const { return rebuilds_; }
  std::size_t candidates() const { return cand_.size(); }
  double skin() const { return skin_; }

 private:
  void rebuild(const LatticeExtent& lattice, const SurfaceView& surface);
  bool still_valid(const LatticeExtent& lattice, const SurfaceView& surface) const;

  /// A run of candidates of one (triangle, family), tested with one FamilyTest.
  struct Group {
    std::int32_t triangle;
    std::int32_t family;
    std::uint32_t begin, end;
  };
  /// A lattice segment [p, p + e_family] near the group's triangle; the slots its forward and
  /// reverse links write to.
  struct Candidate {
    std::int32_t x, y, z;
    std::int32_t forward_slot, reverse_slot;
  };
  /// A (node, direction, triangle) a candidate may report, sorted by (node, direction, triangle);
  /// `run` numbers the distinct (node, direction).
  struct Slot {
    std::int64_t node;
    std::int32_t dir;
    std::int32_t triangle;
    std::int32_t run;
  };
  struct Hit {
    double q, b1, b2;  ///< q < 0: no crossing this step
  };

  double skin_;
  std::int64_t rebuilds_ = 0;
  LatticeExtent lattice_{};
  std::vector<double> reference_;  ///< node coordinates the list was built from
  std::vector<std::int32_t> triangles_;
  std::vector<Group> groups_;
  std::vector<Candidate> cand_;
  std::vector<Slot> slots_;
  std::vector<std::int32_t> run_reverse_;  ///< per run: the run of its reverse link, or -1
  std::vector<Hit> hits_;
  std::vector<std::int32_t> run_out_;  ///< per run: its index in out_ this step, or -1
  std::vector<LinkCut> out_;
  std::vector<std::int32_t> out_run_, reverse_;
};

}  // namespace lbfea::fluid
