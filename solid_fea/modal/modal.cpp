#include "solid_fea/modal/modal.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "solid_fea/assembly/linear_solver.hpp"

namespace lbfea::solid {

double ModalResult::t_min() const {
  return omega_max > 0 ? 2 * M_PI / omega_max : std::numeric_limits<double>::infinity();
}

ModalResult modal_analysis(const SparseMatrix& K, const SparseMatrix& M, bool keep_modes,
                           double zero_tol) {
  Eigen::MatrixXd Kd(K), Md(M);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(
      Kd, Md,
      keep_modes ? Eigen::ComputeEigenvectors | Eigen::Ax_lBx
                 : Eigen::EigenvaluesOnly | Eigen::Ax_lBx);
  ModalResult r;
  const Eigen::VectorXd& w2 = es.eigenvalues();
  r.omega = w2.unaryExpr([](double v) { return std::sqrt(std::max(v, 0.0)); });
  r.omega_max = r.omega.maxCoeff();
  for (Eigen::Index i = 0; i < r.omega.size(); ++i) {
    if (r.omega(i) < zero_tol * r.omega_max)
      ++r.rigid_modes;
    else if (r.omega_min_nonzero == 0)
      r.omega_min_nonzero = r.omega(i);
  }
  if (keep_modes) r.modes = es.eigenvectors();
  return r;
}

double estimate_omega_max(const SparseMatrix& K, const SparseMatrix& M, int iterations) {
  SparseCholesky chol(M);
  if (chol.status() != SolverStatus::Ok) return 0;
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(K.rows(), 1.0, 2.0).unaryExpr([](double x) {
    return std::sin(37 * x);
  });
  double lambda = 0;
  for (int i = 0; i < iterations; ++i) {
    Eigen::VectorXd w = chol.solve(K * v);
    lambda = v.dot(M * w) / v.dot(M * v);  // Rayleigh quotient of M^{-1} K in the M inner product
    v = w / w.norm();
  }
  return std::sqrt(std::max(lambda, 0.0));
}

double newmark_stability_limit(double beta, double gamma, double omega_max) {
  double d = gamma / 2 - beta;
  if (d <= 0) return std::numeric_limits<double>::infinity();
  return 1.0 / std::sqrt(d) / omega_max;
}

}  // namespace lbfea::solid
