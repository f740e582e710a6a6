// Benchmark of the coupling channel (scripts/bench-coupling).
//  1. empty round trip: solid sends a header-only message, fluid answers; median and p99 (us);
//  2. 1 MiB round trip: 1 MiB written into the slot each way;
//  3. coupling share: the traffic of 200 RBC-sized particles (13,000 crossing links each, 48 B per
//     link = 125 MB per step) with a stand-in fluid step (D3Q19 two-array BGK sweep over a
//     128 x 128 x 85 box: the paper's RBC at D = 24 lattice units, 200 cells at 40 % volume fraction)
//     and a stand-in solid step (the links reduced to nodes, paper (2.15)). share =
//     (lock-step time per step over the channel - the same work in one process) / channel time.
// Also prints the machine's bound: a memcpy bandwidth, and the latency of a futex ping-pong.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "coupling_protocol/channel/channel.hpp"
#include "coupling_protocol/channel/segment.hpp"

using namespace lbfea::coupling;
using namespace lbfea::coupling::channel;
using protocol::Kind;
using clk = std::chrono::steady_clock;

namespace {

double us(clk::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

struct Stats { double median, p99; };
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[static_cast<std::size_t>(0.99 * (v.size() - 1))]};
}

/// Round trips of `bytes` payload each way; returns per-trip microseconds (measured by the solid).
std::vector<double> round_trips(std::size_t bytes, int n) {
  const std::size_t slot = bytes + 4096;
  Segment seg = Segment::create(unique_segment_name(), slot, slot, 0);
  WaitPolicy p;
  p.timeout_s = 30;
  pid_t child = ::fork();
  if (child == 0) {
    Segment s = Segment::attach(seg.name());
    Channel ch(s, Role::Fluid, p);
    for (int i = 0; i < n + 100; ++i) {
      ch.receive("msg", i);
      ch.release();
      auto& w = ch.begin_send("slot", i);
      w.begin(Kind::Tractions, Role::Fluid, i, 0, 0);
      if (bytes) std::memset(w.reserve<std::byte>(bytes).data(), i & 0xff, bytes);
      w.finish();
      ch.send();
    }
    ::_exit(0);
  }
  seg.set_pid(Role::Fluid, child);
  Channel ch(seg, Role::Solid, p);
  std::vector<double> t;
  for (int i = 0; i < n + 100; ++i) {
    auto t0 = clk::now();
    auto& w = ch.begin_send("slot", i);
    w.begin(Kind::Surface, Role::Solid, i, 0, 0);
    if (bytes) std::memset(w.reserve<std::byte>(bytes).data(), i & 0xff, bytes);
    w.finish();
    ch.send();
    const std::byte* m = ch.receive("msg", i);
    volatile std::byte sink = m[bytes ? 64 + bytes - 1 : 0];
    (void)sink;
    ch.release();
    if (i >= 100) t.push_back(us(clk::now() - t0));
  }
  ::waitpid(child, nullptr, 0);
  seg.remove();
  return t;
}

// ---- the synthetic 200-RBC scene ----
constexpr std::size_t kParticles = 200, kLinks = 13000, kNodes = 254, kTris = 504;
constexpr std::size_t kNx = 128, kNy = 128, kNz = 85, kCells = kNx * kNy * kNz;

struct FluidWork {
  std::vector<double> f, g;
  FluidWork() : f(19 * kCells, 1.0 / 19), g(19 * kCells) {}
  /// One sweep: read 19 populations, relax toward a uniform equilibrium, write 19 (two arrays).
  void step() {
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < kCells; ++c) {
      double rho = 0;
      for (int q = 0; q < 19; ++q) rho += f[q * kCells + c];
      for (int q = 0; q < 19; ++q) g[q * kCells + c] = f[q * kCells + c] + 0.6 * (rho / 19 - f[q * kCells + c]);
    }
    f.swap(g);
  }
  /// The links of one step, written straight into `out` (a slot or a private buffer).
  void links(protocol::Link* out, long step) const {
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < kParticles; ++p)
      for (std::size_t j = 0; j < kLinks; ++j) {
        protocol::Link& l = out[p * kLinks + j];
        l.particle = static_cast<std::uint32_t>(p);
        l.triangle = static_cast<std::uint32_t>((j * 7919 + step) % kTris);
        l.bary[0] = 0.25;
        l.bary[1] = 0.25;
        const double u = f[(p * kLinks + j) % kCells];
        l.force[0] = u; l.force[1] = -u; l.force[2] = 0.5 * u;
      }
  }
};

/// The solid's use of the links: reduce to nodes with the linear weights (2.15).
double solid_step(const protocol::Link* links, std::vector<double>& nodal) {
  std::fill(nodal.begin(), nodal.end(), 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < kParticles; ++p)
    for (std::size_t j = 0; j < kLinks; ++j) {
      const protocol::Link& l = links[p * kLinks + j];
      const std::size_t node = p * kNodes + (l.triangle % kNodes);
      for (int c = 0; c < 3; ++c) nodal[3 * node + c] += l.force[c];
    }
  return nodal[0];
}

constexpr std::size_t kTrafficBytes = kParticles * kLinks * sizeof(protocol::Link);

double alone_step_ms(int steps) {
  FluidWork fluid;
  std::vector<protocol::Link> buf(kParticles * kLinks);
  std::vector<double> nodal(3 * kParticles * kNodes);
  fluid.step(); fluid.links(buf.data(), 0); solid_step(buf.data(), nodal);  // warm up
  auto t0 = clk::now();
  for (int s = 0; s < steps; ++s) {
    fluid.step();
    fluid.links(buf.data(), s);
    solid_step(buf.data(), nodal);
  }
  return us(clk::now() - t0) / 1e3 / steps;
}

double coupled_step_ms(int steps) {
  const std::size_t slot = kTrafficBytes + 4096;
  Segment seg = Segment::create(unique_segment_name(), slot, 4096, 0);
  WaitPolicy p;
  p.timeout_s = 60;
  pid_t child = ::fork();
  if (child == 0) {  // the fluid: receives the (small) surface signal, computes, writes links in place
    Segment s = Segment::attach(seg.name());
    Channel ch(s, Role::Fluid, p);
    FluidWork fluid;
    for (int i = 0; i < steps + 1; ++i) {
      ch.receive("surface", i);
      ch.release();
      fluid.step();
      auto& w = ch.begin_send("slot", i);
      w.begin(Kind::Tractions, Role::Fluid, i, 0, 0);
      fluid.links(w.reserve<protocol::Link>(kParticles * kLinks).data(), i);
      w.finish();
      ch.send();
    }
    ::_exit(0);
  }
  seg.set_pid(Role::Fluid, child);
  Channel ch(seg, Role::Solid, p);
  std::vector<double> nodal(3 * kParticles * kNodes);
  clk::time_point t0;
  for (int i = 0; i < steps + 1; ++i) {
    if (i == 1) t0 = clk::now();  // step 0 warms up
    auto& w = ch.begin_send("slot", i);
    w.begin(Kind::Surface, Role::Solid, i, 0, 0);
    w.finish();
    ch.send();
    const std::byte* m = ch.receive("tractions", i);
    solid_step(reinterpret_cast<const protocol::Link*>(m + 64), nodal);
    ch.release();
  }
  double ms = us(clk::now() - t0) / 1e3 / steps;
  ::waitpid(child, nullptr, 0);
  seg.remove();
  return ms;
}

double memcpy_gbs() {
  std::vector<char> a(256u << 20, 1), b(256u << 20);
  std::memcpy(b.data(), a.data(), a.size());
  auto t0 = clk::now();
  for (int i = 0; i < 4; ++i) std::memcpy(b.data(), a.data(), a.size());
  return 4.0 * a.size() / (us(clk::now() - t0) * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  bool json = argc > 1 && std::string(argv[1]) == "--json";
  int steps = 10;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--steps") steps = std::max(1, std::atoi(argv[i + 1]));
  remove_stale_segments();
  Stats empty = stats(round_trips(0, 20000));
  Stats mib = stats(round_trips(1u << 20, 500));
  // The coupled run forks before this process starts any OpenMP threads (libgomp does not survive fork).
  double coupled = coupled_step_ms(steps);
  double alone = alone_step_ms(steps);
  double share = std::max(0.0, (coupled - alone) / coupled);
  double bw = memcpy_gbs();
  // Bound for the 1 MiB trip: 2 MiB written + 2 MiB read at memcpy bandwidth (copy = read + write).
  double mib_bound_us = 4.0 * 1048576 / (bw * 1e3) / 2;
  if (json) {
    std::printf("{\"empty_round_trip_us_median\": %.3f, \"empty_round_trip_us_p99\": %.3f, "
                "\"mib_round_trip_us_median\": %.2f, \"mib_round_trip_us_p99\": %.2f, \"coupling_share\": %.4f, "
                "\"step_ms_coupled\": %.2f, \"step_ms_one_process\": %.2f, \"traffic_bytes_per_step\": %zu, "
                "\"machine_memcpy_gb_s\": %.2f, \"mib_round_trip_bound_us\": %.1f}\n",
                empty.median, empty.p99, mib.median, mib.p99, share, coupled, alone, kTrafficBytes, bw, mib_bound_us);
  } else {
    std::printf("empty round trip      median %.2f us  p99 %.2f us   (target <= 20 us median)\n", empty.median, empty.p99);
    std::printf("1 MiB round trip      median %.1f us  p99 %.1f us   (bound ~%.0f us at %.1f GB/s memcpy)\n", mib.median,
                mib.p99, mib_bound_us, bw);
    std::printf("200-RBC step          %.2f ms coupled, %.2f ms in one process, traffic %.0f MB/step\n", coupled,
                alone, kTrafficBytes / 1e6);
    std::printf("coupling share        %.2f %% of the step   (target <= 3 %%)\n", 100 * share);
  }
  return 0;
}
