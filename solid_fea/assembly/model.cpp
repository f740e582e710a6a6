#include "solid_fea/assembly/model.hpp"

#include <stdexcept>

#include <Eigen/Geometry>

#include "solid_fea/element/shell3.hpp"
#include "solid_fea/element/tet4.hpp"

namespace lbfea::solid {

FeModel FeModel::shell_model(const SurfaceMesh& m, const ShellSection& s) {
  FeModel f;
  f.kind = ElementKind::Shell3;
  f.nodes = m.nodes;
  f.triangles = m.triangles;
  f.shell = s;
  return f;
}

FeModel FeModel::solid_model(const VolumeMesh& m, const Elastic& e) {
  FeModel f;
  f.kind = ElementKind::Tet4;
  f.nodes = m.nodes;
  f.tets = m.tets;
  f.solid = e;
  return f;
}

namespace {

template <class ShellMatrix, class TetMatrix>
SparseMatrix assemble(const FeModel& model, ShellMatrix shell_element, TetMatrix tet_element) {
  const int dpn = model.dofs_per_node();
  std::vector<Eigen::Triplet<double, int>> trip;
  auto scatter = [&](const auto& ids, const auto& Ke) {
    const int nn = static_cast<int>(ids.size());
    for (int a = 0; a < nn; ++a)
      for (int b = 0; b < nn; ++b)
        for (int i = 0; i < dpn; ++i)
          for (int j = 0; j < dpn; ++j) {
            double v = Ke(dpn * a + i, dpn * b + j);
            if (v != 0.0) trip.emplace_back(dpn * ids[a] + i, dpn * ids[b] + j, v);
          }
  };
  if (model.kind == ElementKind::Shell3) {
    trip.reserve(model.triangles.size() * 324);
    for (const auto& t : model.triangles)
      scatter(t, shell_element(
                     std::array<Vec3, 3>{model.nodes[t[0]], model.nodes[t[1]], model.nodes[t[2]]}));
  } else {
    trip.reserve(model.tets.size() * 144);
    for (const auto& t : model.tets)
      scatter(t, tet_element(std::array<Vec3, 4>{model.nodes[t[0]], model.nodes[t[1]],
                                                 model.nodes[t[2]], model.nodes[t[3]]}));
  }
  SparseMatrix A(model.dofs(), model.dofs());
  A.setFromTriplets(trip.begin(), trip.end());
  A.makeCompressed();
  return A;
}

}  // namespace

SparseMatrix assemble_stiffness(const FeModel& model) {
  return assemble(
      model, [&](const std::array<Vec3, 3>& x) { return shell_stiffness(x, model.shell); },
      [&](const std::array<Vec3, 4>& x) { return tet4_stiffness(x, model.solid); });
}

SparseMatrix assemble_mass(const FeModel& model, MassKind kind) {
  return assemble(
      model, [&](const std::array<Vec3, 3>& x) { return shell_mass(x, model.shell, kind); },
      [&](const std::array<Vec3, 4>& x) { return tet4_mass(x, model.solid, kind); });
}

Rayleigh Rayleigh::from_ratios(double zeta1, double omega1, double zeta2, double omega2) {
  if (!(omega1 > 0) || !(omega2 > 0) || omega1 == omega2)
    throw std::invalid_argument("Rayleigh damping needs two distinct positive frequencies");
  // zeta_i = alpha / (2 omega_i) + beta omega_i / 2, two equations in alpha, beta.
  Eigen::Matrix2d A;
  A << 0.5 / omega1, 0.5 * omega1, 0.5 / omega2, 0.5 * omega2;
  Eigen::Vector2d ab = A.inverse() * Eigen::Vector2d(zeta1, zeta2);
  return {ab(0), ab(1)};
}

Eigen::VectorXd pressure_load(const FeModel& model,
                              const std::vector<std::array<int, 3>>& triangles,
                              const std::vector<Vec3>& x, double pressure) {
  const int dpn = model.dofs_per_node();
  Eigen::VectorXd F = Eigen::VectorXd::Zero(model.dofs());
  for (const auto& t : triangles) {
    Vec3 an = 0.5 * (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);  // area times outward normal
    for (int k = 0; k < 3; ++k) F.segment<3>(dpn * t[k]) += pressure * an / 3.0;
  }
  return F;
}

std::vector<double> node_masses(const FeModel& model, const SparseMatrix& M) {
  const int dpn = model.dofs_per_node();
  std::vector<double> m(model.nodes.size(), 0.0);
  for (int col = 0; col < M.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(M, col); it; ++it)
      if (it.row() % dpn == 0 && it.col() % dpn == 0) m[it.row() / dpn] += it.value();
  return m;
}

}  // namespace lbfea::solid
