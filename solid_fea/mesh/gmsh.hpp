// Reader for Gmsh meshes, MSH format 4.1 ASCII
// (https://gmsh.info/doc/texinfo/gmsh.html#MSH-file-format), for particle shapes that are not built
// in, and for the node sets that carry supports and loads. Reads $MeshFormat, $PhysicalNames,
// $Entities, $Nodes and $Elements; keeps 1-node points (type 15), 2-node lines (type 1), 3-node
// triangles (type 2) and 4-node tetrahedra (type 4) with the physical groups of their entity, and
// rejects every other element type. Coordinates are taken as lattice units. A malformed file is an
// InputError naming file:line.
//
// Physical groups: Gmsh numbers them per dimension (a physical point 1 and a physical surface 1
// are two groups), and an entity may belong to several. Each group keeps its dimension (0 points,
// 1 lines, 2 surfaces, 3 volumes), its elements and the sorted set of their nodes; an unnamed
// group (no $PhysicalNames line) is named by its tag ("7").
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "solid_fea/mesh/mesh.hpp"

namespace lbfea::solid {

/// One physical group: its elements (indices into GmshMesh's element lists) and their nodes.
struct GmshGroup {
  std::string name;
  int dim = 0;  ///< 0 points, 1 lines, 2 surfaces (triangles), 3 volumes (tets)
  int tag = 0;
  std::vector<int> elements;  ///< into points, lines, triangles or tets (by dim)
  std::vector<int> nodes;     ///< sorted, unique

  /// "point", "line", "surface" or "volume".
  const char* kind() const;
};

struct GmshMesh {
  std::vector<Vec3> nodes;  ///< renumbered 0..n-1 in file order
  std::vector<int> points;  ///< node of each 1-node point element
  std::vector<std::array<int, 2>> lines;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_groups;  ///< physical tag per triangle (0: none)
  std::vector<std::array<int, 4>> tets;
  std::vector<int> tet_groups;
  std::map<int, std::string> group_names;  ///< physical tag -> name (last given for the tag)
  std::vector<GmshGroup> groups;           ///< ordered by (dim, tag)

  /// The groups called `name` (two only when two dimensions share a name).
  std::vector<const GmshGroup*> find_groups(const std::string& name) const;
  /// "clamped (line, 3 nodes), tip (point, 1 node)": for error messages.
  std::string describe_groups() const;

  SurfaceMesh surface() const { return {nodes, triangles}; }
  VolumeMesh volume() const { return {nodes, tets}; }
};

GmshMesh read_gmsh(const std::filesystem::path& file);
GmshMesh parse_gmsh(const std::string& text, const std::string& file_name);

}  // namespace lbfea::solid
