// Static analysis K x = F with constrained DOFs (verification of elements: patch tests, inflated
// sphere, plate bending). Constrained DOFs take prescribed values; the others are solved with
// CHOLMOD on the reduced system K_ff x_f = F_f - K_fc x_c.
// Supports: minimal_supports() picks the 3-2-1 translations that remove the six rigid modes of a
// free body without constraining its deformation (statically determinate).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "solid_fea/assembly/linear_solver.hpp"
#include "solid_fea/assembly/model.hpp"

namespace lbfea::solid {

struct StaticResult {
  Eigen::VectorXd x;  ///< full displacement vector
  SolverStatus status = SolverStatus::NotFactorised;
  std::string message;
  bool ok() const { return status == SolverStatus::Ok; }
};

/// `fixed`: DOF indices; `values`: their prescribed values (same length) or empty for zeros.
StaticResult solve_static(const SparseMatrix& K, const Eigen::VectorXd& F,
                          const std::vector<int>& fixed, const std::vector<double>& values = {});

/// Six translational DOFs removing the rigid motions: node a (farthest from the centre) fixed in
/// x, y, z; node b (farthest from a) in the two directions across a-b; node c (farthest from the
/// line a-b) in the direction normal to the plane a, b, c (the largest component of it).
std::vector<int> minimal_supports(const FeModel& model);

}  // namespace lbfea::solid
