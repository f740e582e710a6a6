// Solvers for K' x = F' (paper (2.11)) with many right-hand sides: the particles of one type are
// the columns of one block, stored row-major (row = DOF, contiguous across particles), so every
// kernel streams the factor once for the whole block and vectorises across particles.
//
// SparseCholesky follows Eigen's shape: analyse the pattern once (CHOLMOD, fill-reducing
// ordering), factorise once, solve many times; failure (matrix not positive definite, CHOLMOD
// error) is reported through status(), never a crash. The factor is taken out of CHOLMOD as a
// simplicial L L^T and applied by our own forward/back substitution, so solves are thread-safe
// (any number of threads may solve different blocks with one factor) and bit-for-bit independent
// of the thread count.
// DenseInverse is the paper's O(n^2) alternative (K'^{-1} precomputed), for comparison.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "solid_fea/assembly/model.hpp"

namespace lbfea::solid {

/// A view of columns [c0, c0 + cols) of a row-major n x P block.
struct BlockRef {
  double* data = nullptr;  ///< element (0, c0)
  long rows = 0, cols = 0;
  long stride = 0;  ///< distance between rows (P)
  double* row(long i) const { return data + i * stride; }
};

enum class SolverStatus { Ok, NotFactorised, NotPositiveDefinite, Failed };

class LinearSolver {
 public:
  virtual ~LinearSolver() = default;
  virtual SolverStatus status() const = 0;
  virtual const std::string& message() const = 0;
  /// B <- A^{-1} B. `work` is per-thread scratch, resized as needed.
  virtual void solve_in_place(const BlockRef& B, std::vector<double>& work) const = 0;
  virtual long factor_nonzeros() const = 0;
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
};

class SparseCholesky final : public LinearSolver {
 public:
  SparseCholesky() = default;
  explicit SparseCholesky(const SparseMatrix& A) { compute(A); }
  SparseCholesky& compute(
      const SparseMatrix& A);  ///< analyse + factorise; A symmetric (full storage)
  SolverStatus status() const override { return status_; }
  const std::string& message() const override { return message_; }
  void solve_in_place(const BlockRef& B, std::vector<double>& work) const override;
  long factor_nonzeros() const override { return static_cast<long>(rx_.size() + dinv_.size()); }

  /// Solve kernels: Tiles (register tiles of 32/16/8/1 right-hand sides, best for 1-7 columns),
  /// Rows (whole block rows as AXPYs, best for wide blocks), Auto (Rows from kWideBlock columns).
  enum class Kernel { Auto, Tiles, Rows };
  void set_kernel(Kernel k) { kernel_ = k; }
  static constexpr long kWideBlock = 8;  // measured crossover (solid_fea/README.md)

 private:
  void solve_rows(const BlockRef& B, std::vector<double>& work) const;
  Kernel kernel_ = Kernel::Auto;
  SolverStatus status_ = SolverStatus::NotFactorised;
  std::string message_ = "not factorised";
  long n_ = 0;
  std::vector<int> perm_;  // A(perm, perm) = L L^T
  // Off-diagonal entries of L by rows (forward sweep) and by columns (= rows of L^T, backward
  // sweep), and 1 / diag(L): both sweeps are "row = (row - sum l_k row_k) / d", which keeps a
  // tile of the right-hand sides in registers.
  std::vector<long> rp_, cp_;
  std::vector<int> ri_, ci_;
  std::vector<double> rx_, cx_, dinv_;
};

class DenseInverse final : public LinearSolver {
 public:
  explicit DenseInverse(const SparseMatrix& A);
  SolverStatus status() const override { return status_; }
  const std::string& message() const override { return message_; }
  void solve_in_place(const BlockRef& B, std::vector<double>& work) const override;
  long factor_nonzeros() const override { return static_cast<long>(inv_.size()); }

 private:
  SolverStatus status_ = SolverStatus::Ok;
  std::string message_ = "ok";
  Eigen::MatrixXd inv_;
};

/// y += A x for a row-major block (A in CSR form, see Csr).
struct Csr {
  std::vector<long> p;
  std::vector<int> j;
  std::vector<double> v;
  long rows = 0;
  static Csr from(const SparseMatrix& A);
  /// Y = alpha * A * X + Y for blocks with the same column count.
  void multiply_add(double alpha, const BlockRef& X, const BlockRef& Y) const;
};

}  // namespace lbfea::solid
