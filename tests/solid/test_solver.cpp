// Linear-solver tests: the CHOLMOD-based factor applied by either solve kernel (register tiles,
// block rows) on any block width solves K' X = B, and failure is reported through status().
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "solid_fea/assembly/linear_solver.hpp"
#include "solid_fea/integrate/newmark.hpp"
#include "solid_fea/mesh/generators.hpp"

using namespace lbfea::solid;

namespace {
SparseMatrix newmark_matrix() {
  SurfaceMesh m = sphere_surface(4.0, 2.0);
  ShellSection s;
  s.material = {1000.0, 0.3, 1.0};
  s.thickness = 0.2;
  FeModel model = FeModel::shell_model(m, s);
  return SparseMatrix(assemble_stiffness(model) + 400.0 * assemble_mass(model, MassKind::Lumped));
}
}  // namespace

// Guards: both kernels, at widths covering every tile path (1, 5, 8, 9, 16, 40), give the dense
// Cholesky solution (both exact; tolerance: round-off times cond(K') ~ 1e5 -> 1e-10 relative).
TEST(SparseCholesky, KernelsMatchDenseSolve) {
  SparseMatrix A = newmark_matrix();
  Eigen::LLT<Eigen::MatrixXd> dense{Eigen::MatrixXd(A)};
  SparseCholesky chol(A);
  ASSERT_EQ(chol.status(), SolverStatus::Ok) << chol.message();
  for (auto kernel : {SparseCholesky::Kernel::Tiles, SparseCholesky::Kernel::Rows}) {
    chol.set_kernel(kernel);
    for (long w : {1L, 5L, 8L, 9L, 16L, 40L}) {
      RowBlock B = RowBlock::Random(A.rows(), w);
      Eigen::MatrixXd expect = dense.solve(Eigen::MatrixXd(B));
      std::vector<double> work;
      chol.solve_in_place({B.data(), B.rows(), w, w}, work);
      EXPECT_LT((Eigen::MatrixXd(B) - expect).norm() / expect.norm(), 1e-10) << "width " << w;
    }
  }
}

// Guards: a singular matrix (a free body's K without mass) is reported, not a crash.
TEST(SparseCholesky, SingularMatrixReportedThroughStatus) {
  SurfaceMesh m = sphere_surface(4.0, 2.0);
  FeModel model = FeModel::shell_model(m, ShellSection{});
  SparseCholesky chol(assemble_stiffness(model));
  EXPECT_NE(chol.status(), SolverStatus::Ok);
  EXPECT_FALSE(chol.message().empty());
}
