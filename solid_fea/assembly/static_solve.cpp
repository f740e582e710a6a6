#include "solid_fea/assembly/static_solve.hpp"

#include <algorithm>

#include <Eigen/Geometry>

namespace lbfea::solid {

StaticResult solve_static(const SparseMatrix& K, const Eigen::VectorXd& F,
                          const std::vector<int>& fixed, const std::vector<double>& values) {
  const int n = static_cast<int>(K.rows());
  std::vector<int> map(n, 0);  // free index, or -1 for fixed
  Eigen::VectorXd xc = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    map[fixed[k]] = -1;
    xc(fixed[k]) = values.empty() ? 0.0 : values[k];
  }
  int nf = 0;
  for (int i = 0; i < n; ++i)
    if (map[i] >= 0) map[i] = nf++;
  Eigen::VectorXd rhs = F - K * xc;
  std::vector<Eigen::Triplet<double, int>> trip;
  for (int col = 0; col < K.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(K, col); it; ++it)
      if (map[it.row()] >= 0 && map[it.col()] >= 0)
        trip.emplace_back(map[it.row()], map[it.col()], it.value());
  SparseMatrix Kff(nf, nf);
  Kff.setFromTriplets(trip.begin(), trip.end());
  Eigen::VectorXd bf(nf);
  for (int i = 0; i < n; ++i)
    if (map[i] >= 0) bf(map[i]) = rhs(i);
  SparseCholesky chol(Kff);
  StaticResult r;
  r.status = chol.status();
  r.message = chol.message();
  r.x = xc;
  if (!r.ok()) return r;
  Eigen::VectorXd xf = chol.solve(bf);
  for (int i = 0; i < n; ++i)
    if (map[i] >= 0) r.x(i) = xf(map[i]);
  return r;
}

std::vector<int> minimal_supports(const FeModel& model) {
  const auto& x = model.nodes;
  const int dpn = model.dofs_per_node();
  Vec3 centre = Vec3::Zero();
  for (const auto& p : x) centre += p;
  centre /= static_cast<double>(x.size());
  auto farthest = [&](auto dist) {
    int best = 0;
    for (int i = 1; i < static_cast<int>(x.size()); ++i)
      if (dist(x[i]) > dist(x[best])) best = i;
    return best;
  };
  int a = farthest([&](const Vec3& p) { return (p - centre).norm(); });
  int b = farthest([&](const Vec3& p) { return (p - x[a]).norm(); });
  Vec3 ab = (x[b] - x[a]).normalized();
  int c = farthest([&](const Vec3& p) { return (p - x[a]).cross(ab).norm(); });
  Vec3 normal = ab.cross(x[c] - x[a]);
  int k_ab;
  ab.cwiseAbs().maxCoeff(&k_ab);
  int k_n;
  normal.cwiseAbs().maxCoeff(&k_n);
  std::vector<int> fixed{dpn * a, dpn * a + 1, dpn * a + 2};
  for (int k = 0; k < 3; ++k)
    if (k != k_ab) fixed.push_back(dpn * b + k);
  fixed.push_back(dpn * c + k_n);
  return fixed;
}

}  // namespace lbfea::solid
