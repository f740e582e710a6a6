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

}  // namespace lbfea::fluid
