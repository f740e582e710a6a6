// Mesh tests: built-in shapes are closed, outward and at the requested edge length; the Gmsh
// reader reads MSH 4.1 and names the line of a malformed file.
#include <gtest/gtest.h>

#include <cmath>

#include "coupling_protocol/case/case_file.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/mesh/gmsh.hpp"

using namespace lbfea::solid;

// Guards: the geodesic sphere is closed (Euler: V - E + F = 2), outward, and its mean edge is
// within 15 % of l_fea (the frequency is an integer: the best f can miss by up to half a step).
TEST(Mesh, SphereIsClosedOutwardAndSized) {
  SurfaceMesh m = sphere_surface(10.0, 2.0);
  MeshQuality q = quality(m);
  const long V = static_cast<long>(m.nodes.size()), F = static_cast<long>(m.triangles.size());
  EXPECT_EQ(V - 3 * F / 2 + F, 2);
  EXPECT_GT(signed_volume(m), 0);
  EXPECT_NEAR(q.mean_edge, 2.0, 0.3);
  EXPECT_GT(q.min_angle_deg, 45);
  // Inscribed polyhedron: volume a little below 4/3 pi R^3 (O(h^2): 1.5 % at h/R = 0.2).
  EXPECT_NEAR(q.volume / (4.0 / 3 * M_PI * 1000), 1.0, 0.03);
}

// Guards: the Evans-Fung red cell at the paper's size: diameter 24, closed and outward, volume
// and area of the normalised shape (docs/formulas.md, "Red blood cell shape": 94 um^3 and 134 um^2
// at R0 = 3.91 um, scaled by (12/3.91)^3 and ^2; tolerance 5 %: faceting at l_fea = 2).
TEST(Mesh, RedBloodCellHasEvansFungSize) {
  SurfaceMesh m = rbc_surface(24.0, 2.0);
  MeshQuality q = quality(m);
  EXPECT_GT(signed_volume(m), 0);
  const double s = 12.0 / 3.91;
  EXPECT_NEAR(q.volume / (94.0 * s * s * s), 1.0, 0.05);
  EXPECT_NEAR(q.area / (134.0 * s * s), 1.0, 0.05);
  double dmax = 0;
  for (const auto& x : m.nodes) dmax = std::max(dmax, 2 * std::hypot(x.x(), x.y()));
  EXPECT_NEAR(dmax, 24.0, 1e-9);
  EXPECT_GT(q.min_angle_deg, 20);
}

// Guards: the tetrahedral ellipsoid has positive tets filling about the ellipsoid's volume and a
// closed boundary surface.
TEST(Mesh, EllipsoidTetsFillTheVolume) {
  VolumeMesh v = ellipsoid_volume(Vec3(3.0, 2.0, 1.5), 0.4);
  for (const auto& t : v.tets)
    ASSERT_GT(tet_volume(v.nodes[t[0]], v.nodes[t[1]], v.nodes[t[2]], v.nodes[t[3]]), 0);
  MeshQuality q = quality(v);
  // Inscribed faceted boundary: the deficit is O((h/c)^2), a few % at h/c ~ 0.25.
  EXPECT_NEAR(q.volume / (4.0 / 3 * M_PI * 9.0), 1.0, 0.05);
  SurfaceMesh s = boundary_surface(v);
  EXPECT_NEAR(signed_volume(s), q.volume, 1e-9 * q.volume);
}

// Guards: fit_volume scales each built-in closed shape (surface and tetrahedral) to enclose the
// analytic volume, about its volume centroid (which stays put), and rejects an inward surface.
// Tolerance 1e-12 relative: one cube root and a rescaling of each coordinate, a few ulp each.
TEST(Mesh, FitVolumeMatchesTheAnalyticVolume) {
  struct Shape {
    const char* name;
    SurfaceMesh mesh;
    double volume;
  };
  const Vec3 axes(4.0, 4.0, 1.1);
  for (Shape sh :
       {Shape{"sphere", sphere_surface(10.0, 2.0), sphere_enclosed_volume(10.0)},
        Shape{"ellipsoid", ellipsoid_surface(axes, 1.0), ellipsoid_enclosed_volume(axes)},
        Shape{"rbc", rbc_surface(24.0, 2.0), rbc_enclosed_volume(24.0)}}) {
    const Vec3 c0 = volume_centroid(sh.mesh);
    const double s = fit_volume(sh.mesh, sh.volume);
    EXPECT_NEAR(signed_volume(sh.mesh) / sh.volume, 1.0, 1e-12) << sh.name;
    EXPECT_LT((volume_centroid(sh.mesh) - c0).norm(), 1e-12 * std::cbrt(sh.volume)) << sh.name;
    EXPECT_GT(s, 1.0) << sh.name;  // nodes on the surface: the polyhedron encloses too little
  }
  VolumeMesh v = ellipsoid_volume(Vec3(3.0, 2.0, 1.5), 0.4);
  fit_volume(v, ellipsoid_enclosed_volume(Vec3(3.0, 2.0, 1.5)));
  EXPECT_NEAR(quality(v).volume / ellipsoid_enclosed_volume(Vec3(3.0, 2.0, 1.5)), 1.0, 1e-12);
  SurfaceMesh inward = sphere_surface(10.0, 3.0);
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  EXPECT_THROW(fit_volume(inward, 1.0), std::invalid_argument);
}

// Guards: the Evans-Fung cell's closed-form volume equals a quadrature of its thickness profile,
// V = 4 pi R0^2 int_0^1 rho z(rho) d rho (rho = sin theta removes the sqrt end point: smooth
// integrand, composite Simpson with 2000 intervals, error ~1e-13), and is the 94 um^3 of
// docs/formulas.md ("Red blood cell shape") at R0 = 3.91 um (quoted to 2 digits: 0.5 %).
TEST(Mesh, RedBloodCellVolumeClosedForm) {
  const double R0 = 12.0;
  const int n = 2000;
  const double h = (M_PI / 2) / n;
  double sum = 0;
  for (int k = 0; k <= n; ++k) {
    const double th = k * h, rho = std::sin(th);
    const double f = rho * evans_fung_half_thickness(rho, R0) * std::cos(th);
    sum += (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2)) * f;
  }
  const double quadrature = 4 * M_PI * R0 * R0 * sum * h / 3;
  EXPECT_NEAR(rbc_enclosed_volume(2 * R0) / quadrature, 1.0, 1e-10);
  EXPECT_NEAR(rbc_enclosed_volume(2 * 3.91), 94.0, 0.5);
}

namespace {
const char* kOneTet = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
1
3 7 "body"
$EndPhysicalNames
$Entities
0 0 0 1
1 0 0 0 1 1 1 1 7 0
$EndEntities
$Nodes
1 4 1 4
3 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
1 1 1 1
3 1 4 1
1 1 2 3 4
$EndElements
)";
}

// Guards: a valid MSH 4.1 file gives its nodes, the tetrahedron with its physical group and name.
TEST(Gmsh, ReadsNodesElementsAndGroups) {
  GmshMesh m = parse_gmsh(kOneTet, "one.msh");
  ASSERT_EQ(m.nodes.size(), 4u);
  ASSERT_EQ(m.tets.size(), 1u);
  EXPECT_EQ(m.tet_groups[0], 7);
  EXPECT_EQ(m.group_names.at(7), "body");
  EXPECT_NEAR(tet_volume(m.nodes[m.tets[0][0]], m.nodes[m.tets[0][1]], m.nodes[m.tets[0][2]],
                         m.nodes[m.tets[0][3]]),
              1.0 / 6, 1e-15);
}

// Guards: a malformed file is an InputError naming file:line (here line 27, the element line,
// which refers to node 9, which does not exist).
TEST(Gmsh, MalformedFileNamesTheLine) {
  std::string bad = kOneTet;
  bad.replace(bad.find("1 1 2 3 4"), 9, "1 1 2 3 9");
  try {
    parse_gmsh(bad, "bad.msh");
    FAIL() << "no error";
  } catch (const lbfea::coupling::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.msh:27:"), std::string::npos) << e.what();
  }
}

// Guards: unsupported element types (second-order triangles, type 9) are refused by name.
TEST(Gmsh, RejectsUnsupportedElements) {
  std::string bad = kOneTet;
  bad.replace(bad.find("3 1 4 1"), 7, "3 1 9 1");
  EXPECT_THROW(parse_gmsh(bad, "t.msh"), lbfea::coupling::InputError);
}

namespace {
// Two triangles (the unit square, z = 0) with a point, a line and the surface in physical groups:
// point group 1 "corner" and line group 1 "edge" share tag 1 in different dimensions (Gmsh numbers
// physical groups per dimension); the line entity is also in line group 5, which has no name.
const char* kSquareGroups = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
0 1 "corner"
1 1 "edge"
2 2 "face"
$EndPhysicalNames
$Entities
1 1 1 0
1 1 0 0 1 1
1 1 0 0 1 1 0 2 1 5 0
1 0 0 0 1 1 0 1 2 0
$EndEntities
$Nodes
1 4 1 4
2 1 0 4
1
2
3
4
0 0 0
1 0 0
1 1 0
0 1 0
$EndNodes
$Elements
3 4 1 4
0 1 15 1
1 2
1 1 1 1
2 2 3
2 1 2 2
3 1 2 3
4 1 3 4
$EndElements
)";
}  // namespace

// Guards: points (type 15) and lines (type 1) are kept with their groups; a group per (dimension,
// physical tag), each with its elements and sorted node set; an entity in two physical groups
// belongs to both; a group without a name is named by its tag.
TEST(Gmsh, KeepsPointAndLineGroupsPerDimension) {
  GmshMesh m = parse_gmsh(kSquareGroups, "square.msh");
  ASSERT_EQ(m.points.size(), 1u);
  EXPECT_EQ(m.points[0], 1);
  ASSERT_EQ(m.lines.size(), 1u);
  EXPECT_EQ(m.lines[0], (std::array<int, 2>{1, 2}));
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.groups.size(), 4u);  // corner (0, 1), edge (1, 1), "5" (1, 5), face (2, 2)
  auto one = [&](const std::string& name) {
    auto g = m.find_groups(name);
    EXPECT_EQ(g.size(), 1u) << name;
    return g.empty() ? GmshGroup{} : *g.front();
  };
  const GmshGroup corner = one("corner"), edge = one("edge"), unnamed = one("5"),
                  face = one("face");
  EXPECT_EQ(corner.dim, 0);
  EXPECT_STREQ(corner.kind(), "point");
  EXPECT_EQ(corner.nodes, (std::vector<int>{1}));
  EXPECT_EQ(edge.dim, 1);
  EXPECT_EQ(edge.tag, 1);
  EXPECT_EQ(edge.nodes, (std::vector<int>{1, 2}));
  EXPECT_EQ(unnamed.nodes, edge.nodes);
  EXPECT_EQ(face.dim, 2);
  EXPECT_EQ(face.elements, (std::vector<int>{0, 1}));
  EXPECT_EQ(face.nodes, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(m.find_groups("nothing").empty());
  EXPECT_NE(m.describe_groups().find("corner (point, 1 node)"), std::string::npos)
      << m.describe_groups();
}

// Guards: an element block whose type does not match its entity's dimension (a line element
// listed on a surface) is a malformed file, named by line.
TEST(Gmsh, RejectsElementOfTheWrongDimension) {
  std::string bad = kSquareGroups;
  bad.replace(bad.find("1 1 1 1\n2 2 3"), 7, "2 1 1 1");
  EXPECT_THROW(parse_gmsh(bad, "t.msh"), lbfea::coupling::InputError);
}
