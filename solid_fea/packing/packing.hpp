// Random packing of particle populations in the fluid's box without overlap (issue 15): the
// start of a dense suspension such as the paper's 40 % of red cells (section 3.6, figure 14a).
//
// Method: Monte-Carlo growth of hard convex hulls (in the spirit of the Lubachevsky-Stillinger
// compression, by moves instead of events).
//  1. Every population particle, shrunk to half its size about its centre, is inserted at a
//     uniformly random centre with a uniformly random orientation (a unit quaternion drawn
//     uniformly from the 4-ball by rejection: uniform on SO(3)), retried until it is clear of the
//     walls and of every particle placed before it (random sequential addition).
//  2. Sweeps: each particle in turn tries a random translation or a small random rotation; the
//     move is kept when the particle stays clear (below). The step sizes adapt so that about 40 %
//     of the moves are kept.
//  3. After each sweep each particle in turn (Gauss-Seidel) grows half way to the largest scale s
//     its constraints certify: for every neighbour within reach, a separating axis n (the cached
//     one, or GJK's best where that one limits) gives the gap n.(c_b - c_a) - s h_a(n) - s_b
//     h_b(-n), linear in s (h the hulls' support functions at scale 1), and so does each wall.
//     A particle grows at most 0.0003 a sweep and at most 0.003 ahead of the smallest: slow, even
//     growth leaves the moves time to rearrange (fast growth cages small particles between grown
//     ones: tried). When every particle has scale 1 the packing is done.
//  4. Jams: when the smallest particle has not grown by 1e-4 (relative) in stall_sweeps sweeps,
//     the packing starts again from a fresh insertion (seeds derived from the populations' and the
//     attempt's number); small boxes jam this way depending on the seed (tried and dropped:
//     shrinking every particle by 5 to 30 % re-forms the same jam; moving the caged particle to a
//     free place packs less).
// "Clear" means: the convex hulls of the meshed surfaces (the very nodes the fluid will see) are at
// least min_gap apart, certified by a separating axis (convex_gap.hpp); each surface is at least
// wall_clearance from a wall face (at least the placement check's one lattice spacing: a surface
// needs a fluid node before the wall); a particle does not meet its own periodic image. Periodic
// axes wrap centres and test the images of every neighbour. Explicit particles ([[solid.particle]],
// the CSV) are fixed obstacles at full size. A red cell's hull fills its dimples, so the true
// surface gap is at least the hull gap; the result's gaps are then measured exactly on the
// triangle meshes (mesh_gap.hpp), independently of the hull test.
// Limits: it gives up after max_restarts + 1 jams or max_sweeps (all attempts together), and
// reports the smallest scale and the volume reached (the sum of s^3 V over the request's). The
// hull test makes face-to-face stacks of red cells (rouleaux) look closer than they are, so the
// reachable fraction of red cells is lower than that of their true shapes (docs/packing.md: 40 %
// packs at min_gap 1.5, 45 % stopped at 0.395).
//
// Reproducibility: each population draws its insertions from std::mt19937_64(seed) (fully
// specified by the C++ standard) with its own uniform mapping (53 random bits), the sweeps from an
// engine seeded by all the populations' seeds; only +, -, *, /, sqrt are used on the way, and the
// files are compiled with -ffp-contract=off, so the same case and meshes give the same packing bit
// for bit on any IEEE-754 machine (the meshes themselves come from generators.cpp, built with the
// project's flags and libm). Single-threaded, so the thread count does not matter either.
// Lattice units; the fluid's frame (box faces at 0 and n).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "solid_fea/packing/convex_gap.hpp"
#include "solid_fea/packing/mesh_gap.hpp"

namespace lbfea::solid::packing {

/// A particle type's meshed surface in its body frame (centre of mass at the origin).
struct Shape {
  std::string name;
  Eigen::Matrix3Xd nodes;  ///< body frame, as the particle system places them at rotation 0
  Triangles triangles;
  double volume = 0.0;  ///< enclosed by the mesh
  VertexSet hull;       ///< the nodes, for the support function
};
Shape make_shape(std::string name, const Eigen::Matrix3Xd& nodes, Triangles triangles);

struct Box {
  std::array<double, 3> size{0, 0, 0};
  std::array<bool, 3> periodic{true, true, true};  ///< else walls at 0 and size (or sheared faces)
  double wall_clearance = 1.0;  ///< a surface must stay at least this far from a wall face
  double volume() const { return size[0] * size[1] * size[2]; }
};

struct Placement {
  int shape = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< body -> lab
};

struct Population {
  int shape = 0;
  long count = 0;
  std::uint64_t seed = 0;
};

struct Problem {
  Box box;
  std::vector<Shape> shapes;
  std::vector<Placement> fixed;  ///< explicit particles: obstacles at full size
  std::vector<Population> populations;
  double min_gap = 1.0;  ///< required clear gap between hulls (lattice units)
  long max_sweeps = 20000;
  long stall_sweeps = 1000;
  long max_restarts = 4;  ///< fresh insertions after a jam before giving up
};

struct Result {
  bool done = false;  ///< every population particle at full size
  std::vector<Placement>
      particles;                ///< the populations', in order (centres wrapped on periodic axes)
  double scale = 0.0;           ///< the smallest particle's scale (1 when done)
  double volume_reached = 0.0;  ///< sum of s^3 V over sum of V: the share of the request placed
  long sweeps = 0;
  long restarts = 0;        ///< fresh insertions after jams
  double acceptance = 0.0;  ///< fraction of moves kept
  double seconds = 0.0;     ///< wall time
  std::string why;          ///< when not done: what stopped it
};

Result pack(const Problem& problem);

/// Uniform doubles in [0, 1) from 53 bits of a std::mt19937_64 draw, and a uniformly random
/// orientation, both the same on every machine.
double uniform01(std::uint64_t bits);

/// Exact gaps of a set of placed particles (mesh_gap.hpp): the smallest surface-to-surface distance
/// over every pair (periodic images included) and the smallest distance of a surface from a wall
/// face; +inf where there is none.
struct Gaps {
  double surface = 0.0, wall = 0.0;
  long pair_a = -1, pair_b = -1;  ///< the closest pair
  long pairs_measured = 0;        ///< pairs within reach of each other, measured on the meshes
  bool nested = false;            ///< a particle's centre lies inside another's surface
};
Gaps measure_gaps(const Box& box, const std::vector<Shape>& shapes,
                  const std::vector<Placement>& particles, double reach);

/// Node positions of a placed particle (lab frame).
Eigen::Matrix3Xd placed_nodes(const Shape& s, const Placement& p);

}  // namespace lbfea::solid::packing
