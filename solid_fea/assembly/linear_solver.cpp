#include "solid_fea/assembly/linear_solver.hpp"

#include <cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

#include <Eigen/Cholesky>

namespace lbfea::solid {

Eigen::VectorXd LinearSolver::solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd x = b;
  std::vector<double> work;
  solve_in_place({x.data(), x.size(), 1, 1}, work);
  return x;
}

SparseCholesky& SparseCholesky::compute(const SparseMatrix& A_full) {
  n_ = A_full.rows();
  SparseMatrix A = A_full.triangularView<Eigen::Lower>();  // CHOLMOD stype -1: lower part used
  A.makeCompressed();
  cholmod_common c;
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;
  // Factorised once per particle type and applied every step: worth trying every ordering and
  // keeping the one with the least fill (solve cost is proportional to nnz(L)).
  c.nmethods = 3;
  c.method[0].ordering = CHOLMOD_AMD;
  c.method[1].ordering = CHOLMOD_METIS;
  c.method[2].ordering = CHOLMOD_NESDIS;
  c.postorder = 1;
  cholmod_sparse view{};
  view.nrow = view.ncol = static_cast<size_t>(n_);
  view.nzmax = static_cast<size_t>(A.nonZeros());
  view.p = A.outerIndexPtr();
  view.i = A.innerIndexPtr();
  view.x = A.valuePtr();
  view.stype = -1;
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  view.packed = 1;
  cholmod_factor* L = cholmod_analyze(&view, &c);
  if (L == nullptr) {
    status_ = SolverStatus::Failed;
    message_ = "CHOLMOD analyse failed (status " + std::to_string(c.status) + ")";
    cholmod_finish(&c);
    return *this;
  }
  cholmod_factorize(&view, L, &c);
  if (c.status == CHOLMOD_NOT_POSDEF || L->minor < L->n) {
    status_ = SolverStatus::NotPositiveDefinite;
    message_ = "matrix is not positive definite (column " + std::to_string(L->minor) + " of " +
               std::to_string(n_) +
               "): a free particle needs mass, or a static problem needs supports";
  } else if (c.status < 0) {
    status_ = SolverStatus::Failed;
    message_ = "CHOLMOD factorise failed (status " + std::to_string(c.status) + ")";
  } else {
    cholmod_change_factor(CHOLMOD_REAL, 1, 0, 1, 1, L, &c);  // simplicial, packed, L L^T
    if (c.status < 0 || !L->is_ll || L->is_super) {
      status_ = SolverStatus::Failed;
      message_ = "CHOLMOD could not convert the factor to simplicial form";
    } else {
      const int* Lp = static_cast<const int*>(L->p);
      const int* Li = static_cast<const int*>(L->i);
      const double* Lx = static_cast<const double*>(L->x);
      const int* P = static_cast<const int*>(L->Perm);
      perm_.assign(P, P + n_);
      status_ = SolverStatus::Ok;
      message_ = "ok";
      dinv_.assign(n_, 0.0);
      cp_.assign(n_ + 1, 0);
      rp_.assign(n_ + 1, 0);
      for (long j = 0; j < n_; ++j) {
        if (Lp[j] == Lp[j + 1] || Li[Lp[j]] != j) {
          status_ = SolverStatus::Failed;
          message_ = "unexpected CHOLMOD factor layout (diagonal not first)";
          break;
        }
        dinv_[j] = 1.0 / Lx[Lp[j]];
        for (long k = Lp[j] + 1; k < Lp[j + 1]; ++k) ++rp_[Li[k] + 1];
        cp_[j + 1] = cp_[j] + (Lp[j + 1] - Lp[j] - 1);
      }
      if (status_ == SolverStatus::Ok) {
        // A singular matrix (a free body's K) can factorise with round-off pivots; pivots
        // (L_jj^2) below 1e-14 of the largest mean a numerically singular matrix.
        double lo = 1e300, hi = 0;
        for (long j = 0; j < n_; ++j) {
          const double p = 1.0 / (dinv_[j] * dinv_[j]);
          lo = std::min(lo, p);
          hi = std::max(hi, p);
        }
        if (lo < 1e-14 * hi) {
          status_ = SolverStatus::NotPositiveDefinite;
          message_ =
              "matrix is numerically singular (smallest pivot " + std::to_string(lo / hi) +
              " of the largest): a free particle needs mass, or a static problem needs supports";
        }
      }
      if (status_ == SolverStatus::Ok) {
        for (long i = 0; i < n_; ++i) rp_[i + 1] += rp_[i];
        ri_.resize(rp_[n_]);
        rx_.resize(rp_[n_]);
        ci_.resize(cp_[n_]);
        cx_.resize(cp_[n_]);
        std::vector<long> fill(rp_.begin(), rp_.end() - 1);
        for (long j = 0; j < n_; ++j)
          for (long k = Lp[j] + 1; k < Lp[j + 1]; ++k) {
            const long q = cp_[j] + (k - Lp[j] - 1);
            ci_[q] = Li[k];
            cx_[q] = Lx[k];
            const long r = fill[Li[k]]++;
            ri_[r] = static_cast<int>(j);
            rx_[r] = Lx[k];
          }
      }
    }
  }
  cholmod_free_factor(&L, &c);
  cholmod_finish(&c);
  return *this;
}

namespace {

// One triangular sweep over rows in `order` (+1 forward, -1 backward) on a tile of W columns
// starting at c0 of the n x m row-major block Y: y_i = (y_i - sum_k l_ik y_k) dinv_i.
template <int W>
void sweep_tile(double* Y, long n, long m, long c0, bool forward, const long* ptr, const int* idx,
                const double* val, const double* dinv) {
  // The subtractions happen in the same order, as explicit fused multiply-adds, as in the row
  // kernel (solve_rows), so a column's result does not depend on the kernel or the tile it falls
  // in: bit-identical for any split of the particles across threads.
  for (long s = 0; s < n; ++s) {
    const long i = forward ? s : n - 1 - s;
    double acc[W];
    double* yi = Y + i * m + c0;
#pragma omp simd
    for (int c = 0; c < W; ++c) acc[c] = yi[c];
    for (long k = ptr[i]; k < ptr[i + 1]; ++k) {
      const double l = val[k];
      const double* yk = Y + static_cast<long>(idx[k]) * m + c0;
#pragma omp simd
      for (int c = 0; c < W; ++c) acc[c] = std::fma(-l, yk[c], acc[c]);
    }
    const double d = dinv[i];
#pragma omp simd
    for (int c = 0; c < W; ++c) yi[c] = acc[c] * d;
  }
}

}  // namespace

void SparseCholesky::solve_in_place(const BlockRef& B, std::vector<double>& work) const {
  if (kernel_ == Kernel::Rows || (kernel_ == Kernel::Auto && B.cols >= kWideBlock)) {
    solve_rows(B, work);
    return;
  }
  // Tiles of up to 32 right-hand sides, each copied (permuted) into a contiguous n x w buffer
  // that stays in L2 through both sweeps; the factor is streamed once per tile and sweep.
  const long n = n_, m = B.cols;
  constexpr long kTile = 32;
  work.resize(static_cast<size_t>(n * std::min(m, kTile)));
  double* W = work.data();
  for (long c0 = 0; c0 < m; c0 += kTile) {
    const long w = std::min(kTile, m - c0);
    for (long k = 0; k < n; ++k) std::memcpy(W + k * w, B.row(perm_[k]) + c0, sizeof(double) * w);
    // Sub-tiles of 32, 16, 8 and 1 columns keep the accumulators in registers.
    long c = 0;
    auto run = [&](auto width) {
      constexpr int Wd = decltype(width)::value;
      for (; c + Wd <= w; c += Wd) {
        sweep_tile<Wd>(W, n, w, c, true, rp_.data(), ri_.data(), rx_.data(),
                       dinv_.data());  // L y = b
        sweep_tile<Wd>(W, n, w, c, false, cp_.data(), ci_.data(), cx_.data(),
                       dinv_.data());  // L^T x = y
      }
    };
    run(std::integral_constant<int, 32>{});
    run(std::integral_constant<int, 16>{});
    run(std::integral_constant<int, 8>{});
    run(std::integral_constant<int, 1>{});
    for (long k = 0; k < n; ++k) std::memcpy(B.row(perm_[k]) + c0, W + k * w, sizeof(double) * w);
  }
}

void SparseCholesky::solve_rows(const BlockRef& B, std::vector<double>& work) const {
  // Whole rows of the block at a time: the forward sweep scatters column j of L into the rows
  // below (AXPYs of the block width), the backward sweep gathers them.
  const long n = n_, m = B.cols;
  work.resize(static_cast<size_t>(n * m));
  double* W = work.data();
  for (long k = 0; k < n; ++k) std::memcpy(W + k * m, B.row(perm_[k]), sizeof(double) * m);
  for (long j = 0; j < n; ++j) {
    double* yj = W + j * m;
    const double d = dinv_[j];
#pragma omp simd
    for (long c = 0; c < m; ++c) yj[c] *= d;
    for (long k = cp_[j]; k < cp_[j + 1]; ++k) {
      double* yi = W + static_cast<long>(ci_[k]) * m;
      const double l = cx_[k];
#pragma omp simd
      for (long c = 0; c < m; ++c) yi[c] = std::fma(-l, yj[c], yi[c]);
    }
  }
  for (long j = n - 1; j >= 0; --j) {
    double* xj = W + j * m;
    for (long k = cp_[j]; k < cp_[j + 1]; ++k) {
      const double* xi = W + static_cast<long>(ci_[k]) * m;
      const double l = cx_[k];
#pragma omp simd
      for (long c = 0; c < m; ++c) xj[c] = std::fma(-l, xi[c], xj[c]);
    }
    const double d = dinv_[j];
#pragma omp simd
    for (long c = 0; c < m; ++c) xj[c] *= d;
  }
  for (long k = 0; k < n; ++k) std::memcpy(B.row(perm_[k]), W + k * m, sizeof(double) * m);
}

DenseInverse::DenseInverse(const SparseMatrix& A) {
  Eigen::MatrixXd D = Eigen::MatrixXd(A);
  Eigen::LLT<Eigen::MatrixXd> llt(D);
  if (llt.info() != Eigen::Success) {
    status_ = SolverStatus::NotPositiveDefinite;
    message_ = "matrix is not positive definite";
    return;
  }
  inv_ = llt.solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
}

void DenseInverse::solve_in_place(const BlockRef& B, std::vector<double>& work) const {
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using View = Eigen::Map<RowMat, Eigen::Unaligned, Eigen::OuterStride<>>;
  const long n = B.rows, m = B.cols;
  work.resize(static_cast<size_t>(n * m));
  View b(B.data, n, m, Eigen::OuterStride<>(B.stride));
  Eigen::Map<RowMat> w(work.data(), n, m);
  w.noalias() = inv_ * b;
  b = w;
}

Csr Csr::from(const SparseMatrix& A) {
  Eigen::SparseMatrix<double, Eigen::RowMajor, int> R = A;
  R.makeCompressed();
  Csr c;
  c.rows = R.rows();
  c.p.assign(R.outerIndexPtr(), R.outerIndexPtr() + R.rows() + 1);
  c.j.assign(R.innerIndexPtr(), R.innerIndexPtr() + R.nonZeros());
  c.v.assign(R.valuePtr(), R.valuePtr() + R.nonZeros());
  return c;
}

void Csr::multiply_add(double alpha, const BlockRef& X, const BlockRef& Y) const {
  const long m = X.cols;
  for (long i = 0; i < rows; ++i) {
    double* y = Y.row(i);
    for (long k = p[i]; k < p[i + 1]; ++k) {
      const double a = alpha * v[k];
      const double* x = X.row(j[k]);
#pragma omp simd
      for (long c = 0; c < m; ++c) y[c] = std::fma(a, x[c], y[c]);
    }
  }
}

}  // namespace lbfea::solid
