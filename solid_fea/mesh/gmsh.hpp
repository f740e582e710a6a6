// Reader for Gmsh meshes, MSH format 4.1 ASCII
// (https://gmsh.info/doc/texinfo/gmsh.html#MSH-file-format), for particle shapes that are not built
// in. Reads $MeshFormat, $PhysicalNames, $Entities, $Nodes and $Elements; keeps 3-node triangles
// (type 2) and 4-node tetrahedra (type 4) with the physical group of their entity, skips points
// (15) and lines (1), and rejects every other element type. Coordinates are taken as lattice units.
// A malformed file is an InputError naming file:line.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

struct GmshMesh {
  std::vector<Vec3> nodes;  ///< renumbered 0..n-1 in file order
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_groups;  ///< physical tag per triangle (0: none)
  std::vector<std::array<int, 4>> tets;
  std::vector<int> tet_groups;
  std::map<int, std::string> group_names;  ///< physical tag -> name

  SurfaceMesh surface() const { return {nodes, triangles}; }
  VolumeMesh volume() const { return {nodes, tets}; }
};

GmshMesh read_gmsh(const std::filesystem::path& file);
GmshMesh parse_gmsh(const std::string& text, const std::string& file_name);

}  // namespace lbfea::solid
