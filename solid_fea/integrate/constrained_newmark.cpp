#include "solid_fea/integrate/constrained_newmark.hpp"

#include <algorithm>

namespace lbfea::solid {

namespace {

// The rows `rows` and columns `cols` of A (index lists into A's numbering).
SparseMatrix pick(const SparseMatrix& A, const std::vector<int>& rows,
                  const std::vector<int>& cols) {
  std::vector<int> r(A.rows(), -1), c(A.cols(), -1);
  for (std::size_t i = 0; i < rows.size(); ++i) r[rows[i]] = static_cast<int>(i);
  for (std::size_t i = 0; i < cols.size(); ++i) c[cols[i]] = static_cast<int>(i);
  std::vector<Eigen::Triplet<double, int>> t;
  for (int col = 0; col < A.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(A, col); it; ++it)
      if (r[it.row()] >= 0 && c[it.col()] >= 0)
        t.emplace_back(r[it.row()], c[it.col()], it.value());
  SparseMatrix B(static_cast<int>(rows.size()), static_cast<int>(cols.size()));
  B.setFromTriplets(t.begin(), t.end());
  return B;
}

}  // namespace

ConstrainedNewmark::ConstrainedNewmark(const SparseMatrix& K, const SparseMatrix& M,
                                       Rayleigh damping, NewmarkParams p, SolverKind solver,
                                       Constraints held)
    : n_(K.rows()), held_(std::move(held)) {
  for (int i = 0; i < n_; ++i)
    if (!std::binary_search(held_.dofs.begin(), held_.dofs.end(), i)) free_.push_back(i);
  K_fc_ = pick(K, free_, held_.dofs);
  stepper_ = std::make_unique<NewmarkStepper>(pick(K, free_, free_), pick(M, free_, free_), damping,
                                              p, solver);
  s_.resize(static_cast<long>(free_.size()), 1);
  x_ = v_ = Eigen::VectorXd::Zero(n_);
}

Eigen::VectorXd ConstrainedNewmark::free_load(const Eigen::VectorXd& F, double factor) const {
  Eigen::VectorXd f(static_cast<long>(free_.size()));
  for (std::size_t i = 0; i < free_.size(); ++i) f(static_cast<long>(i)) = F(free_[i]);
  if (!held_.empty()) {
    const Eigen::VectorXd xc =
        factor * Eigen::Map<const Eigen::VectorXd>(held_.values.data(), held_.values.size());
    f -= K_fc_ * xc;
  }
  return f;
}

void ConstrainedNewmark::scatter() {
  const double dt = stepper_->params().dt;
  for (std::size_t k = 0; k < held_.dofs.size(); ++k) {
    const double xc = factor_ * held_.values[k];
    v_(held_.dofs[k]) = time_ > 0 ? (xc - x_(held_.dofs[k])) / dt : 0.0;
    x_(held_.dofs[k]) = xc;
  }
  for (std::size_t i = 0; i < free_.size(); ++i) {
    x_(free_[i]) = s_.x(static_cast<long>(i), 0);
    v_(free_[i]) = s_.v(static_cast<long>(i), 0);
  }
}

void ConstrainedNewmark::start(const Eigen::VectorXd& F, double factor) {
  time_ = 0;
  factor_ = factor;
  s_.resize(static_cast<long>(free_.size()), 1);
  const RowBlock f = free_load(F, factor);
  stepper_->initial_acceleration(f, s_, 0, 1);
  x_.setZero();
  v_.setZero();
  scatter();
}

void ConstrainedNewmark::step(const Eigen::VectorXd& F, double factor) {
  const RowBlock f = free_load(F, factor);
  stepper_->step(f, s_, 0, 1, work_);
  time_ += stepper_->params().dt;
  factor_ = factor;
  scatter();
}

}  // namespace lbfea::solid
