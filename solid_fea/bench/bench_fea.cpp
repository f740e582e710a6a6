// bench-fea: time per particle step of the FE particle solver (nodal forces in, positions and
// velocities out, body-frame update included) for the paper-resolution RBC (500 triangles, the
// paper's 504) and a 980-triangle sphere, at 1, 10, 200 particles on 1 and 2 threads; beside it
// the same work with a dense precomputed inverse of K' (the paper's O(n^2) approach), batched the
// same way. Also measured in the same run, the machine's bounds for the kernels used:
//   sparse, >= 8 particles per thread (row kernel: AXPYs of the block width): flops of one
//           particle step (4 nnz(L) for the two triangular solves, 2 nnz(M) + 2 nnz(K) for the
//           right-hand side) at the measured in-cache AXPY rate of this core at that width;
//   sparse, < 8 per thread (register-tile kernel): the factor (12 bytes per entry, two sweeps)
//           streamed once per particle, at the measured read bandwidth of a buffer its size;
//   dense:  2 n^2 flops at the measured dense GEMM rate (Eigen, n x n times n x 100).
// Usage: bench-fea [--json] [--quick]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/particle/particle_system.hpp"

using namespace lbfea::solid;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Per-particle-step time (microseconds) of `P` particles of `type` on `threads` threads.
double time_steps(const std::shared_ptr<const FeParticleType>& type, int P, int threads,
                  double min_seconds) {
  ParticleSystem sys(threads);
  int t = sys.add_type(type);
  for (int p = 0; p < P; ++p)
    sys.add_particle(
        t, {Vec3(50.0 * p, 0, 0), Vec3(0.01 * p, 0.02, 0), Vec3(1e-3, 0, 0), Vec3(0, 0, 1e-3)});
  const long n = static_cast<long>(type->model().nodes.size());
  std::vector<NodalForces> f(P);
  for (int p = 0; p < P; ++p) {
    f[p].force.resize(3, n);
    for (long i = 0; i < n; ++i)
      f[p].force.col(i) = 1e-5 * Vec3(std::sin(i + p), std::cos(2.0 * i), std::sin(3.0 * i - p));
  }
  for (int k = 0; k < 3; ++k) sys.step(f);  // warm-up (first step sets accelerations)
  long steps = 0;
  auto t0 = Clock::now();
  do {
    sys.step(f);
    ++steps;
  } while (seconds_since(t0) < min_seconds);
  return seconds_since(t0) / (static_cast<double>(steps) * P) * 1e6;
}

// In-cache AXPY rate (flop/s) on one core with vectors of length m (the particle block width).
double axpy_rate(long m) {
  const long rows = 64;
  std::vector<double> x(rows * m, 1.0), y(rows * m, 0.5);
  long reps = 0;
  auto t0 = Clock::now();
  double el = 0;
  do {
    for (long r = 1; r < rows; ++r) {
      const double a = 1e-9 * r;
      const double* xr = x.data() + (r - 1) * m;
      double* yr = y.data() + r * m;
#pragma omp simd
      for (long c = 0; c < m; ++c) yr[c] -= a * xr[c];
    }
    ++reps;
    el = seconds_since(t0);
  } while (el < 0.2);
  volatile double sink = y[m + 1];
  (void)sink;
  return 2.0 * (rows - 1) * m * reps / el;
}

// Read bandwidth (bytes/s) of a buffer of `bytes`, streamed repeatedly (it stays in L2/L3 when
// small).
double read_bandwidth(std::size_t bytes) {
  std::vector<double> a(bytes / 8, 1.0);
  double s = 0, el = 0;
  long reps = 0;
  auto t0 = Clock::now();
  do {
#pragma omp simd reduction(+ : s)
    for (std::size_t i = 0; i < a.size(); ++i) s += a[i];
    ++reps;
    el = seconds_since(t0);
  } while (el < 0.2);
  volatile double sink = s;
  (void)sink;
  return static_cast<double>(bytes) * reps / el;
}

double gemm_rate(long n, long cols) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n), B = Eigen::MatrixXd::Random(n, cols),
                  C(n, cols);
  C.noalias() = A * B;
  long reps = 0;
  auto t0 = Clock::now();
  double el = 0;
  do {
    C.noalias() = A * B;
    ++reps;
    el = seconds_since(t0);
  } while (el < 0.3);
  return 2.0 * n * n * cols * reps / el;
}

}  // namespace

int main(int argc, char** argv) {
  bool json_out = false, quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json"))
      json_out = true;
    else if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else {
      std::fprintf(stderr, "usage: bench-fea [--json] [--quick]\n");
      return 2;
    }
  }
  Eigen::setNbThreads(1);  // threads come from the particle split only
  const double min_s = quick ? 0.05 : 0.4;
  ShellSection s = from_membrane(0.02, 0.0044, 0.48, 1.0);  // the RBC case's membrane
  FeTypeOptions sparse_opt, dense_opt;
  sparse_opt.newmark.dt = dense_opt.newmark.dt = 0.5;
  dense_opt.solver = SolverKind::Dense;
  struct MeshCase {
    std::string name;
    SurfaceMesh mesh;
  };
  std::vector<MeshCase> meshes{{"rbc", rbc_surface(24.0, 2.4)},
                               {"sphere", sphere_surface_frequency(10.0, 7)}};
  nlohmann::json out = {{"results", nlohmann::json::array()}, {"meshes", nlohmann::json::object()}};
  const double axpy1 = axpy_rate(100), axpy200 = axpy_rate(200), axpy10 = axpy_rate(10);
  out["bounds"]["axpy_gflops_per_core"] = {
      {"width_10", axpy10 * 1e-9}, {"width_100", axpy1 * 1e-9}, {"width_200", axpy200 * 1e-9}};
  if (!json_out)
    std::printf(
        "machine: in-cache AXPY %.2f / %.2f / %.2f GFlop/s per core at block width 10 / 100 / "
        "200\n",
        axpy10 * 1e-9, axpy1 * 1e-9, axpy200 * 1e-9);
  for (const auto& mc : meshes) {
    auto sparse = std::make_shared<FeParticleType>(mc.name, FeModel::shell_model(mc.mesh, s),
                                                   mc.mesh.triangles, sparse_opt);
    auto dense = std::make_shared<FeParticleType>(mc.name, FeModel::shell_model(mc.mesh, s),
                                                  mc.mesh.triangles, dense_opt);
    const long n = sparse->model().dofs();
    const double flops_sparse = 4.0 * sparse->stepper().solver().factor_nonzeros() +
                                2.0 * sparse->M().nonZeros() + 2.0 * sparse->K().nonZeros();
    const double flops_dense = 2.0 * n * n;
    const double gemm = gemm_rate(n, 100);
    const double factor_bytes = 2.0 * 12.0 * sparse->stepper().solver().factor_nonzeros();
    const double bandwidth = read_bandwidth(static_cast<std::size_t>(factor_bytes / 2));
    out["meshes"][mc.name] = {{"triangles", mc.mesh.triangles.size()},
                              {"nodes", mc.mesh.nodes.size()},
                              {"dofs", n},
                              {"factor_nonzeros", sparse->stepper().solver().factor_nonzeros()},
                              {"flops_per_particle_step_sparse", flops_sparse},
                              {"flops_per_particle_step_dense", flops_dense},
                              {"gemm_gflops_per_core", gemm * 1e-9},
                              {"factor_read_gbytes_per_s", bandwidth * 1e-9}};
    if (!json_out)
      std::printf(
          "\n%s: %zu triangles, %ld DOF, nnz(L) %ld; per particle step %.3g Mflop sparse, %.3g "
          "Mflop dense; "
          "GEMM %.1f GFlop/s per core; factor read %.1f GB/s\n%10s %8s %14s %14s %14s %14s\n",
          mc.name.c_str(), mc.mesh.triangles.size(), n,
          sparse->stepper().solver().factor_nonzeros(), flops_sparse * 1e-6, flops_dense * 1e-6,
          gemm * 1e-9, bandwidth * 1e-9, "particles", "threads", "sparse us", "bound us",
          "dense us", "bound us");
    for (int P : {1, 10, 200})
      for (int threads : {1, 2}) {
        const double us = time_steps(sparse, P, threads, min_s),
                     dus = time_steps(dense, P, threads, min_s);
        const int used = std::clamp(P / 8, 1, threads);  // ParticleSystem: >= 8 per thread
        const double width = static_cast<double>(P) / used;
        const double rate = width >= 150 ? axpy200 : width >= 50 ? axpy1 : axpy10;
        const double bound = width >= 8 ? flops_sparse / (rate * used) * 1e6
                                        : factor_bytes / bandwidth * 1e6 / width / used;
        const double dbound = flops_dense / (gemm * used) * 1e6;
        out["results"].push_back({{"mesh", mc.name},
                                  {"particles", P},
                                  {"threads", threads},
                                  {"us_per_particle_step", us},
                                  {"dense_us_per_particle_step", dus},
                                  {"bound_us_per_particle_step", bound},
                                  {"dense_bound_us_per_particle_step", dbound}});
        if (!json_out)
          std::printf("%10d %8d %14.2f %14.2f %14.2f %14.2f\n", P, threads, us, bound, dus, dbound);
      }
  }
  if (json_out) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
