// Newmark time integration (newmark.hpp, paper (2.9)-(2.12)) of one supported structure in the
// lab frame: M x'' + C x' + K x = F with some DOFs held (boundary_conditions.hpp). The free DOFs f
// obey
//   M_ff x_f'' + C_ff x_f' + K_ff x_f = F_f - K_fc x_c,
// solved by a NewmarkStepper on the reduced matrices (K'_ff factorised once). The held DOFs take
// `factor * value` (the load factor of the step, so a prescribed support displacement follows the
// case's history like the loads). Limits: the held DOFs' own velocity and acceleration are not fed
// back (C_fc x_c', M_fc x_c''): exact for supports held at constant values (zero included); for a
// prescribed value that changes in time it drops the inertia and damping coupling of the moving
// support (zero for lumped mass without stiffness-proportional damping).
// Unlike ParticleSystem there is no body frame: a supported structure does not move as a body.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "solid_fea/assembly/boundary_conditions.hpp"
#include "solid_fea/integrate/newmark.hpp"

namespace lbfea::solid {

class ConstrainedNewmark {
 public:
  /// `held`: the constrained DOFs with their values at load factor 1.
  ConstrainedNewmark(const SparseMatrix& K, const SparseMatrix& M, Rayleigh damping,
                     NewmarkParams p, SolverKind solver, Constraints held);

  SolverStatus status() const { return stepper_->solver().status(); }
  const std::string& message() const { return stepper_->solver().message(); }

  /// At rest in the reference state with the held DOFs at `factor` times their values; the
  /// accelerations from equilibrium under F (full DOF layout).
  void start(const Eigen::VectorXd& F, double factor);
  /// One step to the loads F and load factor of the step's end.
  void step(const Eigen::VectorXd& F, double factor);

  const Eigen::VectorXd& displacement() const { return x_; }  ///< full DOF layout
  const Eigen::VectorXd& velocity() const { return v_; }
  double time() const { return time_; }
  double dt() const { return stepper_->params().dt; }

 private:
  Eigen::VectorXd free_load(const Eigen::VectorXd& F, double factor) const;
  void scatter();

  long n_;
  Constraints held_;
  std::vector<int> free_;  ///< full index of each free DOF
  SparseMatrix K_fc_;
  std::unique_ptr<NewmarkStepper> stepper_;
  StateBlocks s_;
  NewmarkWorkspace work_;
  Eigen::VectorXd x_, v_;
  double factor_ = 0, time_ = 0;
};

}  // namespace lbfea::solid
