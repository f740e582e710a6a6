// A triangulated sphere for standalone fluid runs: an icosahedron subdivided `level` times, its
// vertices projected onto the sphere (20 * 4^level triangles, counter-clockwise seen from outside).
// Mean edge length ~ 1.1 R / 2^level, so l_FEA = 2 at R = 10 is level 3 (paper section 2.4).
//
// This is a stand-in: in a coupled run the surface comes from the solid (solid_fea's mesher, sent
// through coupling_protocol), since fluid_lbm may not include solid_fea. Units: lattice.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace lbfea::fluid {

struct TriangleMesh {
  std::vector<double> xyz;              ///< 3 per node
  std::vector<std::int32_t> triangles;  ///< 3 node ids per triangle, outward normals
  std::size_t node_count() const { return xyz.size() / 3; }
  double mean_edge_length() const;
  double volume() const;  ///< enclosed volume (divergence theorem)
  double area() const;
};

TriangleMesh icosphere(int level, double radius, const std::array<double, 3>& centre);
/// A class-I geodesic sphere of any frequency n: each icosahedron face cut into n^2 triangles (20
/// n^2 triangles, 10 n^2 + 2 nodes; n = 2^level is the icosphere's mesh), mean edge ~ 1.1 R / n, so
/// that l_FEA can be chosen between the icosphere's halvings (R = 10: n = 4, 5, 7
/// give 2.8, 2.2, 1.6).
TriangleMesh geodesic_sphere(int frequency, double radius, const std::array<double, 3>& centre);

}  // namespace lbfea::fluid
