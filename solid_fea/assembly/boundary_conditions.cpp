#include "solid_fea/assembly/boundary_conditions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace lbfea::solid {

namespace {
const char* kComponents[] = {"ux", "uy", "uz", "rx", "ry", "rz"};

std::string vec_text(const Vec3& v) {
  char buf[120];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", v.x(), v.y(), v.z());
  return buf;
}
}  // namespace

const char* to_string(Component c) {
  return kComponents[static_cast<int>(c)];
}

bool component_of(const std::string& word, Component& c) {
  for (int k = 0; k < 6; ++k)
    if (word == kComponents[k]) {
      c = static_cast<Component>(k);
      return true;
    }
  return false;
}

Constraints merge_supports(const std::vector<NodeSupport>& supports, const FeModel& model,
                           int* conflict) {
  const int dpn = model.dofs_per_node();
  std::map<int, double> held;
  if (conflict) *conflict = -1;
  for (const auto& s : supports)
    for (int n : s.nodes)
      for (int k = 0; k < dpn; ++k) {
        if (!s.fixed[k]) continue;
        auto [it, fresh] = held.emplace(dpn * n + k, s.value[k]);
        if (!fresh && it->second != s.value[k] && conflict && *conflict < 0) *conflict = it->first;
      }
  Constraints c;
  for (const auto& [dof, v] : held) {
    c.dofs.push_back(dof);
    c.values.push_back(v);
  }
  return c;
}

std::vector<std::string> free_rigid_motions(const FeModel& model, const std::vector<int>& fixed) {
  // Rigid modes (columns): translations, then rotations about the centroid scaled by the mesh
  // size so both kinds have displacements of the same order; rows: the constrained DOFs.
  const int dpn = model.dofs_per_node();
  Vec3 c = Vec3::Zero();
  for (const auto& x : model.nodes) c += x;
  c /= static_cast<double>(model.nodes.size());
  double L = 0;
  for (const auto& x : model.nodes) L = std::max(L, (x - c).norm());
  if (L == 0) L = 1;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(std::max<std::size_t>(fixed.size(), 1), 6);
  for (std::size_t r = 0; r < fixed.size(); ++r) {
    const int node = fixed[r] / dpn, k = fixed[r] % dpn;
    const Vec3 d = (model.nodes[static_cast<std::size_t>(node)] - c) / L;
    if (k < 3) {
      C(r, k) = 1;  // translation
      // rotation w: u = L w x d, component k
      const Vec3 e = Vec3::Unit(k);
      const Vec3 col = d.cross(e);  // (w x d) . e = w . (d x e)
      for (int j = 0; j < 3; ++j) C(r, 3 + j) = col(j);
    } else {
      C(r, k) = 1;  // theta = w (scaled by L: theta L = w L, same scale as the translations)
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  std::vector<std::string> motions;
  // Constraint rows have unit size, so a rigid motion that is held has a singular value of order
  // one (at least ~1/(node count)); round-off gives ~1e-15.
  const double tol = 1e-8;
  for (int j = 0; j < 6; ++j) {
    const double s = j < sv.size() && fixed.size() > 0 ? sv(j) : 0.0;
    if (s > tol) continue;
    const Eigen::VectorXd q = svd.matrixV().col(j);
    const Vec3 t = q.head<3>(), w = q.tail<3>() / L;  // u(x) = t + w x (x - c)
    if (w.norm() * L < 1e-6 * q.norm()) {
      motions.push_back("translation along " + vec_text(t.normalized()));
    } else {
      const Vec3 p = c + w.cross(t) / w.squaredNorm();
      std::string m =
          "rotation about the axis " + vec_text(w.normalized()) + " through " + vec_text(p);
      if (std::abs(w.dot(t)) > 1e-6 * t.norm() * w.norm()) m += " (with a slide along it)";
      motions.push_back(m);
    }
  }
  return motions;
}

Vec3 reaction_force(const SparseMatrix& K, const Eigen::VectorXd& x, const Eigen::VectorXd& F,
                    int dofs_per_node, const std::vector<int>& nodes,
                    const std::vector<int>& constrained) {
  const Eigen::VectorXd r = K * x - F;
  Vec3 sum = Vec3::Zero();
  for (int n : nodes)
    for (int k = 0; k < 3; ++k) {
      const int dof = dofs_per_node * n + k;
      if (std::binary_search(constrained.begin(), constrained.end(), dof)) sum(k) += r(dof);
    }
  return sum;
}

std::vector<double> uniform_node_weights(const GmshMesh& mesh, const GmshGroup& group) {
  std::map<int, double> w;
  double total = 0;
  auto add = [&](int node, double v) {
    w[node] += v;
    total += v;
  };
  const auto& X = mesh.nodes;
  for (int e : group.elements) {
    switch (group.dim) {
      case 0:
        add(mesh.points[e], 1.0);
        break;
      case 1: {
        const auto& l = mesh.lines[e];
        const double len = (X[l[1]] - X[l[0]]).norm();
        for (int n : l) add(n, len / 2);
        break;
      }
      case 2: {
        const auto& t = mesh.triangles[e];
        const double a = 0.5 * (X[t[1]] - X[t[0]]).cross(X[t[2]] - X[t[0]]).norm();
        for (int n : t) add(n, a / 3);
        break;
      }
      default: {
        const auto& t = mesh.tets[e];
        const double v = std::abs(tet_volume(X[t[0]], X[t[1]], X[t[2]], X[t[3]]));
        for (int n : t) add(n, v / 4);
      }
    }
  }
  std::vector<double> out;
  for (int n : group.nodes) out.push_back(total > 0 ? w[n] / total : 1.0 / group.nodes.size());
  return out;
}

void GroupLoads::add_force(const GmshMesh& mesh, const GmshGroup& group, const Vec3& total) {
  const std::vector<double> w = uniform_node_weights(mesh, group);
  for (std::size_t i = 0; i < group.nodes.size(); ++i) dead_.col(group.nodes[i]) += w[i] * total;
  any_ = true;
}

void GroupLoads::add_traction(const GmshMesh& mesh, const GmshGroup& group, const Vec3& traction) {
  const auto& X = mesh.nodes;
  for (int e : group.elements) {
    const auto& t = mesh.triangles[e];
    const double a = 0.5 * (X[t[1]] - X[t[0]]).cross(X[t[2]] - X[t[0]]).norm();
    for (int n : t) dead_.col(n) += traction * a / 3;
  }
  any_ = true;
}

void GroupLoads::add_pressure(const GmshMesh& mesh, const GmshGroup& group, double pressure) {
  for (int e : group.elements) {
    pressure_triangles_.push_back(mesh.triangles[e]);
    pressures_.push_back(pressure);
  }
  any_ = true;
}

Eigen::Matrix3Xd GroupLoads::at(const Eigen::Matrix3Xd& r, double factor) const {
  Eigen::Matrix3Xd f = factor * dead_;
  for (std::size_t e = 0; e < pressure_triangles_.size(); ++e) {
    const auto& t = pressure_triangles_[e];
    const Vec3 an = 0.5 * (r.col(t[1]) - r.col(t[0])).cross(r.col(t[2]) - r.col(t[0]));
    for (int n : t) f.col(n) += factor * pressures_[e] * an / 3.0;
  }
  return f;
}

}  // namespace lbfea::solid
