#include "solid_fea/app/group_conditions.hpp"

#include <algorithm>

namespace lbfea::solid {

using coupling::Case;
using coupling::CaseTable;

void add_group_sections(coupling::Schema& schema) {
  auto& s =
      schema
          .section("solid.support",
                   "supports on a Gmsh physical group of the first type (static and transient "
                   "runs); repeat for several")
          .repeated();
  s.string("group").required().help("physical group name in the type's gmsh_file");
  s.strings("fix").required().help(
      "components held: any of ux, uy, uz (translations), rx, ry, rz (rotations, shells only)");
  s.reals("displacement")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Length)
      .help("prescribed ux, uy, uz of the fixed translations (scaled by the load history)");
  s.reals("rotation")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .help("prescribed rx, ry, rz (rad) of the fixed rotations (scaled by the load history)");

  auto& l = schema
                .section("solid.load.group",
                         "a load on a Gmsh physical group of the first type; repeat for several")
                .repeated();
  l.string("group").required().help("physical group name in the type's gmsh_file");
  l.reals("force")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Force)
      .help(
          "total force on the group (not per node), spread uniformly over its elements: equal "
          "shares on a point group, by length on lines, by area on surfaces, by volume on volumes");
  l.reals("traction")
      .def(std::vector<double>{0, 0, 0})
      .length(3)
      .dimension(coupling::units::dim::Stress)
      .help(
          "force per area in a fixed direction (surface groups): t A / 3 to each triangle corner");
  l.real("pressure")
      .def(0.0)
      .dimension(coupling::units::dim::Stress)
      .help(
          "pressure along each triangle's normal (x1 - x0) x (x2 - x0) (surface groups; > 0 "
          "inflates an outward-oriented surface); follows the deformed geometry");
}

bool has_group_conditions(const Case& c) {
  return !c.tables("solid.support").empty() || !c.tables("solid.load.group").empty();
}

namespace {

const GmshGroup& find_group(const CaseTable& t, const GmshMesh& mesh) {
  const std::string& name = t.string("group");
  const auto found = mesh.find_groups(name);
  if (found.empty())
    t.fail("group", "is not a physical group of the mesh; its groups: " + mesh.describe_groups());
  if (found.size() > 1)
    t.fail("group", "names groups of two dimensions (" + std::string(found[0]->kind()) + " and " +
                        found[1]->kind() + "); give them different names in Gmsh");
  return *found.front();
}

void note(GroupConditions& gc, const GmshGroup& g, bool support) {
  for (auto& r : gc.groups)
    if (r.name == g.name) {
      r.support = r.support || support;
      return;
    }
  gc.groups.push_back({g.name, g.kind(), g.nodes, support});
}

}  // namespace

GroupConditions resolve_group_conditions(const Case& c, const GmshMesh* mesh,
                                         const FeModel& model) {
  GroupConditions gc;
  gc.loads = GroupLoads(static_cast<long>(model.nodes.size()));
  const auto& supports = c.tables("solid.support");
  const auto& loads = c.tables("solid.load.group");
  if (supports.empty() && loads.empty()) return gc;
  const CaseTable& first = !supports.empty() ? supports.front() : loads.front();
  if (!mesh)
    first.fail("group",
               "refers to a Gmsh physical group, but the first [[solid.type]] is not a Gmsh mesh; "
               "use shape = \"gmsh\" with a gmsh_file that has physical groups");
  const CaseTable& s = c.table("solid");
  // "minimal" is the default (and what case.resolved.toml writes): the groups replace it.
  if (!supports.empty() && s.string("supports") != "minimal")
    s.fail("supports",
           "is given together with [[solid.support]]: the groups give the supports; remove "
           "solid.supports (or the [[solid.support]] sections)");
  const bool shell = model.dofs_per_node() == 6;
  for (const auto& t : supports) {
    const GmshGroup& g = find_group(t, *mesh);
    NodeSupport ns;
    ns.nodes = g.nodes;
    const auto& fix = t.strings("fix");
    if (fix.empty())
      t.fail("fix", "is empty; list the held components, e.g. [\"ux\", \"uy\", \"uz\"]");
    for (const auto& w : fix) {
      Component k;
      if (!component_of(w, k))
        t.fail("fix", "has \"" + w + "\", which is not a component; use ux, uy, uz, rx, ry, rz");
      if (static_cast<int>(k) >= 3 && !shell)
        t.fail("fix", "holds the rotation \"" + w +
                          "\", but a solid (tetrahedral) mesh has no rotational DOFs; hold "
                          "translations only (a clamp is ux, uy, uz on a surface group)");
      ns.fixed[static_cast<int>(k)] = true;
    }
    const auto& d = t.reals("displacement");
    const auto& r = t.reals("rotation");
    for (int k = 0; k < 6; ++k) {
      const double v = k < 3 ? d[k] : r[k - 3];
      if (v != 0 && !ns.fixed[k])
        t.fail(k < 3 ? "displacement" : "rotation",
               std::string("prescribes ") + to_string(static_cast<Component>(k)) +
                   ", which fix does not hold; add \"" + to_string(static_cast<Component>(k)) +
                   "\" to solid.support.fix or set the value to 0");
      ns.value[k] = v;
    }
    if (!shell && (r[0] != 0 || r[1] != 0 || r[2] != 0))
      t.fail("rotation", "applies to shells only");
    gc.supports.push_back(ns);
    note(gc, g, true);
  }
  if (!supports.empty()) {
    int conflict = -1;
    gc.held = merge_supports(gc.supports, model, &conflict);
    if (conflict >= 0) {
      const int dpn = model.dofs_per_node();
      supports.front().fail("group",
                            "and another [[solid.support]] hold " +
                                std::string(to_string(static_cast<Component>(conflict % dpn))) +
                                " of node " + std::to_string(conflict / dpn) +
                                " at different values; make them agree");
    }
    gc.first_support = &supports.front();
  }
  for (const auto& t : loads) {
    const GmshGroup& g = find_group(t, *mesh);
    const bool surface = g.dim == 2;
    const bool any = t.given("force") || t.given("traction") || t.given("pressure");
    if (!any) t.fail("group", "has no load; give force, traction or pressure");
    const auto& f = t.reals("force");
    const auto& tr = t.reals("traction");
    const double p = t.real("pressure");
    // Zero values (what case.resolved.toml writes for the unused keys) add nothing.
    const bool has_traction = tr[0] != 0 || tr[1] != 0 || tr[2] != 0;
    for (const auto& [key, used] : {std::pair{"traction", has_traction}, {"pressure", p != 0}})
      if (used && !surface)
        t.fail(key, std::string("needs a surface group, but ") + g.name + " is a " + g.kind() +
                        " group; use force (a total force) on it, or name a surface group; "
                        "groups: " +
                        mesh->describe_groups());
    if (f[0] != 0 || f[1] != 0 || f[2] != 0) gc.loads.add_force(*mesh, g, Vec3(f[0], f[1], f[2]));
    if (has_traction) gc.loads.add_traction(*mesh, g, Vec3(tr[0], tr[1], tr[2]));
    if (p != 0) gc.loads.add_pressure(*mesh, g, p);
    note(gc, g, false);
  }
  return gc;
}

}  // namespace lbfea::solid
