#include "fluid_lbm/particle/icosphere.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

namespace lbfea::fluid {
namespace {

std::array<double, 3> corner(const TriangleMesh& m, std::int32_t n) {
  return {m.xyz[3 * std::size_t(n)], m.xyz[3 * std::size_t(n) + 1], m.xyz[3 * std::size_t(n) + 2]};
}

}  // namespace

double TriangleMesh::mean_edge_length() const {
  double sum = 0.0;
  for (std::size_t t = 0; t < triangles.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const auto a = corner(*this, triangles[t + e]), b = corner(*this, triangles[t + (e + 1) % 3]);
      sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                       (a[2] - b[2]) * (a[2] - b[2]));
    }
  return triangles.empty() ? 0.0 : sum / double(triangles.size());
}

double TriangleMesh::volume() const {
  double v = 0.0;
  for (std::size_t t = 0; t < triangles.size(); t += 3) {
    const auto a = corner(*this, triangles[t]), b = corner(*this, triangles[t + 1]),
               c = corner(*this, triangles[t + 2]);
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6.0;
}

double TriangleMesh::area() const {
  double s = 0.0;
  for (std::size_t t = 0; t < triangles.size(); t += 3) {
    const auto a = corner(*this, triangles[t]), b = corner(*this, triangles[t + 1]),
               c = corner(*this, triangles[t + 2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    s += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return s;
}

namespace {

const double kGolden = (1.0 + std::sqrt(5.0)) / 2.0;
const std::array<std::array<double, 3>, 12> kIcosahedron = {{{-1, kGolden, 0},
                                                             {1, kGolden, 0},
                                                             {-1, -kGolden, 0},
                                                             {1, -kGolden, 0},
                                                             {0, -1, kGolden},
                                                             {0, 1, kGolden},
                                                             {0, -1, -kGolden},
                                                             {0, 1, -kGolden},
                                                             {kGolden, 0, -1},
                                                             {kGolden, 0, 1},
                                                             {-kGolden, 0, -1},
                                                             {-kGolden, 0, 1}}};
const std::array<std::array<int, 3>, 20> kFaces = {
    {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
     {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
     {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}}};

TriangleMesh on_sphere(const std::vector<std::array<double, 3>>& v,
                       const std::vector<std::array<int, 3>>& f, double radius,
                       const std::array<double, 3>& centre) {
  TriangleMesh m;
  for (const auto& p : v) {
    const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int d = 0; d < 3; ++d)
      m.xyz.push_back(centre[std::size_t(d)] + radius * p[std::size_t(d)] / n);
  }
  for (const auto& t : f)
    for (int k : t) m.triangles.push_back(k);
  return m;
}

}  // namespace

TriangleMesh icosphere(int level, double radius, const std::array<double, 3>& centre) {
  std::vector<std::array<double, 3>> v(kIcosahedron.begin(), kIcosahedron.end());
  std::vector<std::array<int, 3>> f(kFaces.begin(), kFaces.end());
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      v.push_back({(v[a][0] + v[b][0]) / 2, (v[a][1] + v[b][1]) / 2, (v[a][2] + v[b][2]) / 2});
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& t : f) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({t[1], b, a});
      next.push_back({t[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  return on_sphere(v, f, radius, centre);
}

TriangleMesh geodesic_sphere(int frequency, double radius, const std::array<double, 3>& centre) {
  if (frequency < 1) throw std::invalid_argument("geodesic_sphere: frequency must be >= 1");
  const int n = frequency;
  std::vector<std::array<double, 3>> v;
  std::vector<std::array<int, 3>> f;
  // A point (i A + j B + k C) / n of a face ABC, i + j + k = n, named by its nonzero
  // (corner, weight) pairs so that the faces sharing an edge or a corner share its node.
  std::map<std::vector<std::pair<int, int>>, int> index;
  for (const auto& face : kFaces) {
    auto point = [&](int i, int j) {
      const int w[3] = {n - i - j, i, j};
      std::vector<std::pair<int, int>> key;
      for (int k = 0; k < 3; ++k)
        if (w[k] > 0) key.emplace_back(face[std::size_t(k)], w[k]);
      std::sort(key.begin(), key.end());
      if (auto it = index.find(key); it != index.end()) return it->second;
      std::array<double, 3> x{0, 0, 0};
      for (const auto& [corner, weight] : key)
        for (int d = 0; d < 3; ++d)
          x[std::size_t(d)] += kIcosahedron[std::size_t(corner)][std::size_t(d)] * weight / n;
      v.push_back(x);
      return index[key] = int(v.size()) - 1;
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        f.push_back({point(i, j), point(i + 1, j), point(i, j + 1)});
        if (i + j + 1 < n) f.push_back({point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)});
      }
  }
  return on_sphere(v, f, radius, centre);
}

}  // namespace lbfea::fluid
