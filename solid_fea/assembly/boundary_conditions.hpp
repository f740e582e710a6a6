// Supports and loads on node sets (Gmsh physical groups, gmsh.hpp) for the standalone static and
// transient solid runs: the discrete boundary conditions of K x = F (static_solve.hpp) and of
// M x'' + C x' + K x = F (constrained_newmark.hpp). Lattice units throughout.
//
// Supports: per node set, any subset of the components ux, uy, uz (translations) and rx, ry, rz
// (rotations, shells only) held at a prescribed value (0 by default). `Constraints` is the merged,
// sorted list of DOFs; `free_rigid_motions` says which rigid motions the supports leave free (a
// static run needs none).
//
// Loads, per unit load factor (the case's history scales them all):
//  * a total force on a group, spread as a uniform distribution over the group's elements and
//    integrated with the linear shape functions: a point group shares it equally, a line group by
//    length (L/2 to each end of each line), a surface group by area (A/3 to each corner), a volume
//    group by volume (V/4); the nodal forces sum to the total exactly;
//  * a traction (force per area, fixed direction) on a surface group: t A / 3 to each corner of
//    each triangle (the consistent load of a constant traction on a linear triangle);
//  * a pressure on a surface group: p A n / 3 to each corner, n the unit normal of the triangle's
//    node order ((x1 - x0) x (x2 - x0)), so p > 0 pushes along n (inflates a surface whose normals
//    point out, like solid.load.pressure). It follows the current geometry; the others are dead.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solid_fea/assembly/linear_solver.hpp"
#include "solid_fea/assembly/model.hpp"
#include "solid_fea/mesh/gmsh.hpp"

namespace lbfea::solid {

/// A node's DOF component: translations 0..2, rotations 3..5 (shells: DOF order of model.hpp).
enum class Component { Ux = 0, Uy, Uz, Rx, Ry, Rz };

/// "ux" .. "rz"; `component_of` returns false for any other word.
const char* to_string(Component c);
bool component_of(const std::string& word, Component& c);

/// One support: the components held on a node set, with their prescribed values.
struct NodeSupport {
  std::vector<int> nodes;
  std::array<bool, 6> fixed{};
  std::array<double, 6> value{};  ///< prescribed value of each fixed component
};

/// Constrained DOFs (sorted, unique) and their values, the form solve_static takes.
struct Constraints {
  std::vector<int> dofs;
  std::vector<double> values;
  bool empty() const { return dofs.empty(); }
};

/// Merges the supports on `model`'s DOF layout. A DOF held by two supports with different values
/// sets `conflict` to its index (else -1); the first value is kept.
Constraints merge_supports(const std::vector<NodeSupport>& supports, const FeModel& model,
                           int* conflict = nullptr);

/// The rigid motions of `model` that leave every constrained DOF unchanged, each described in
/// words ("translation along (1, 0, 0)", "rotation about the axis (0, 0, 1) through (3, 0, 0)");
/// empty when the constraints remove all six.
std::vector<std::string> free_rigid_motions(const FeModel& model, const std::vector<int>& fixed);

/// Sum of the reaction forces K x - F over the translational DOFs of `nodes` that are constrained.
Vec3 reaction_force(const SparseMatrix& K, const Eigen::VectorXd& x, const Eigen::VectorXd& F,
                    int dofs_per_node, const std::vector<int>& nodes,
                    const std::vector<int>& constrained);

/// Nodal forces on the nodes of one mesh from loads on its groups (see the header comment).
class GroupLoads {
 public:
  explicit GroupLoads(long node_count) : dead_(Eigen::Matrix3Xd::Zero(3, node_count)) {}

  void add_force(const GmshMesh& mesh, const GmshGroup& group, const Vec3& total);
  void add_traction(const GmshMesh& mesh, const GmshGroup& group, const Vec3& traction);
  void add_pressure(const GmshMesh& mesh, const GmshGroup& group, double pressure);
  bool empty() const { return !any_; }

  /// `factor` times the loads, on the nodes at `positions` (3 x node count, lab frame).
  Eigen::Matrix3Xd at(const Eigen::Matrix3Xd& positions, double factor) const;

 private:
  Eigen::Matrix3Xd dead_;
  std::vector<std::array<int, 3>> pressure_triangles_;
  std::vector<double> pressures_;
  bool any_ = false;
};

/// Per-node weights (sum 1) of a uniform distribution over the group's elements, consistent with
/// linear shape functions; nodes in `group.nodes` order.
std::vector<double> uniform_node_weights(const GmshMesh& mesh, const GmshGroup& group);

}  // namespace lbfea::solid
