// Supports and loads on the Gmsh physical groups of the first [[solid.type]] (shape = "gmsh"), for
// the standalone static and transient runs (solid_case.hpp):
//   [[solid.support]]     group, fix (any of ux uy uz rx ry rz; rotations for shells only),
//                         displacement / rotation (prescribed values of the fixed components);
//   [[solid.load.group]]  group, force (the total on the group, spread uniformly over its points,
//                         lines, triangles or tets), traction (force per area, surface groups),
//                         pressure (along the triangle normals, surface groups).
// Loads and prescribed values are scaled by the [solid.load] history. The discrete meaning of each
// is in solid_fea/assembly/boundary_conditions.hpp. Every mistake is an InputError naming the file,
// line and key and listing the mesh's groups: an unknown or ambiguous group, a group of the wrong
// kind for the key, a rotation on a tet mesh, solid.supports given as well, supports that leave a
// rigid motion in a static run (checked by the caller with free_rigid_motions).
#pragma once

#include <string>
#include <vector>

#include "coupling_protocol/case/case_file.hpp"
#include "solid_fea/assembly/boundary_conditions.hpp"
#include "solid_fea/mesh/gmsh.hpp"

namespace lbfea::solid {

/// Adds [[solid.support]] and [[solid.load.group]] to `schema`.
void add_group_sections(coupling::Schema& schema);

/// Whether the case has either section.
bool has_group_conditions(const coupling::Case& c);

/// A group named by the case, for the summary: its nodes and whether it is a support.
struct ReportedGroup {
  std::string name;
  std::string kind;
  std::vector<int> nodes;
  bool support = false;
};

struct GroupConditions {
  std::vector<NodeSupport> supports;
  Constraints held;  ///< merged supports (values at load factor 1)
  GroupLoads loads{0};
  std::vector<ReportedGroup> groups;                   ///< each group once, in the case's order
  const coupling::CaseTable* first_support = nullptr;  ///< for errors on the supports as a whole
};

/// Resolves the case's group sections against `mesh`, the Gmsh mesh of the first type, built as
/// `model` (same node numbering). `mesh` is null when that type is not a Gmsh mesh (an error when
/// the sections are present).
GroupConditions resolve_group_conditions(const coupling::Case& c, const GmshMesh* mesh,
                                         const FeModel& model);

}  // namespace lbfea::solid
