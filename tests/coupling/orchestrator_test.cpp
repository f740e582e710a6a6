// Integration tests: `lbfea run` on a coupled synthetic case with the stand-in solver executables,
// started as a user would, over real shared memory: a clean run, the fault behaviours (kill -9,
// SIGSTOP, SIGINT), stale segments, record/replay and restart bit for bit.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "coupling_protocol/io/h5.hpp"

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

namespace {

const fs::path kBin = fs::path(LBFEA_BINARY_DIR) / "bin";
const fs::path kCase = fs::path(LBFEA_SOURCE_DIR) / "cases" / "coupling_synthetic.toml";

fs::path scratch(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("lbfea-coupling-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

/// Starts `exe args...` with stderr to `err`; the stand-ins replace lbfea-fluid / lbfea-solid.
pid_t start(const fs::path& exe, std::vector<std::string> args, const fs::path& err) {
  pid_t pid = ::fork();
  if (pid == 0) {
    FILE* f = std::fopen(err.c_str(), "w");
    if (f) ::dup2(fileno(f), 2);
    ::setenv("LBFEA_FLUID_EXE", (kBin / "coupling_peer_fluid").c_str(), 1);
    ::setenv("LBFEA_SOLID_EXE", (kBin / "coupling_peer_solid").c_str(), 1);
    args.insert(args.begin(), exe.string());
    std::vector<char*> c;
    for (auto& a : args) c.push_back(a.data());
    c.push_back(nullptr);
    ::execv(exe.c_str(), c.data());
    ::_exit(127);
  }
  return pid;
}

int finish(pid_t pid, double timeout_s = 60) {
  auto t0 = clock_type::now();
  int st = 0;
  while (::waitpid(pid, &st, WNOHANG) != pid) {
    if (std::chrono::duration<double>(clock_type::now() - t0).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

int run(std::vector<std::string> args, const fs::path& err, const fs::path& exe = kBin / "lbfea") {
  return finish(start(exe, std::move(args), err));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

/// The solver processes the orchestrator started (its children), once both are up.
std::vector<pid_t> solvers_of(pid_t orchestrator) {
  for (int i = 0; i < 400; ++i) {
    std::ifstream in("/proc/" + std::to_string(orchestrator) + "/task/" + std::to_string(orchestrator) + "/children");
    std::vector<pid_t> kids;
    for (pid_t p; in >> p;) kids.push_back(p);
    if (kids.size() == 2) return kids;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return {};
}

/// argv[0] of a process: tells the fluid stand-in from the solid one.
std::string exe_of(pid_t pid) {
  std::error_code ec;
  return fs::read_symlink("/proc/" + std::to_string(pid) + "/exe", ec).filename().string();
}

pid_t solver(pid_t orchestrator, const std::string& which) {
  for (pid_t p : solvers_of(orchestrator))
    if (exe_of(p).find(which) != std::string::npos) return p;
  return -1;
}

bool segments_of(pid_t orchestrator) {
  for (const auto& e : fs::directory_iterator("/dev/shm"))
    if (e.path().filename().string().rfind("lbfea-" + std::to_string(orchestrator) + "-", 0) == 0) return true;
  return false;
}

std::vector<std::string> long_run(const fs::path& out, const std::string& timeout = "10.0") {
  return {"run", kCase.string(), "--out", out.string(), "--steps", "100000000", "--quiet",
          "--set", "coupling.timeout_s=" + timeout, "--set", "coupling.checkpoint_interval=2000"};
}

/// Waits until the run has written its first checkpoint, then a seeded random extra delay.
void wait_into_run(const fs::path& out, unsigned seed) {
  for (int i = 0; i < 500 && !fs::exists(out / "solid" / "checkpoint.json"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::mt19937 rng(seed);
  std::this_thread::sleep_for(std::chrono::milliseconds(50 + rng() % 300));
}

void expect_kill_handled(const std::string& victim, unsigned seed) {
  const fs::path out = scratch("kill-" + victim), err = out.string() + ".stderr";
  pid_t orch = start(kBin / "lbfea", long_run(out), err);
  wait_into_run(out, seed);
  pid_t v = solver(orch, victim);
  ASSERT_GT(v, 0);
  ASSERT_EQ(::kill(v, SIGKILL), 0);
  auto t0 = clock_type::now();
  const int code = finish(orch, 20);
  const double took = std::chrono::duration<double>(clock_type::now() - t0).count();
  EXPECT_EQ(code, 4) << slurp(err);
  // The survivor sees the death within a wait slice; 2 s is the bound.
  EXPECT_LT(took, 2.0);
  const std::string survivor = victim == "fluid" ? "solid" : "fluid";
  EXPECT_EQ(summary(out / survivor).value("status", ""), "peer_failure");
  EXPECT_EQ(summary(out).value("status", ""), "peer_failure");
  EXPECT_NE(slurp(err).find("lbfea-" + victim + " failed"), std::string::npos) << slurp(err);
  EXPECT_FALSE(segments_of(orch));
  for (pid_t p : {v}) EXPECT_NE(::kill(p, 0), 0);
  // What was written before the failure stays readable.
  auto ck = nlohmann::json::parse(slurp(out / survivor / "checkpoint.json"));
  lbfea::coupling::io::H5Reader r(out / survivor / ck.at("file").get<std::string>());
  EXPECT_TRUE(r.has("step"));
}

}  // namespace

// Guards: a coupled run completes, both solvers and the orchestrator report ok, nothing is left behind.
TEST(Orchestrator, CoupledRunCompletes) {
  const fs::path out = scratch("ok"), err = out.string() + ".stderr";
  pid_t orch = start(kBin / "lbfea", {"run", kCase.string(), "--out", out.string(), "--steps", "40", "--quiet"}, err);
  ASSERT_EQ(finish(orch), 0) << slurp(err);
  EXPECT_EQ(summary(out).value("status", ""), "ok");
  EXPECT_EQ(summary(out).value("steps", 0), 40);
  EXPECT_EQ(summary(out / "fluid").value("status", ""), "ok");
  EXPECT_EQ(summary(out / "solid").value("status", ""), "ok");
  EXPECT_NE(slurp(out / "case.resolved.toml").find("[coupling]"), std::string::npos);
  EXPECT_FALSE(segments_of(orch));
}

// Guards: kill -9 of the solid mid-run: the fluid exits 4 saying so, the orchestrator names the solid.
TEST(Orchestrator, KilledSolidIsReported) { expect_kill_handled("solid", 11); }

// Guards: kill -9 of the fluid mid-run: the same, the other way round.
TEST(Orchestrator, KilledFluidIsReported) { expect_kill_handled("fluid", 12); }

// Guards: a stopped (hung) peer is detected by timeout; the orchestrator ends it and exits 4.
TEST(Orchestrator, HungPeerIsDetected) {
  const fs::path out = scratch("hang"), err = out.string() + ".stderr";
  pid_t orch = start(kBin / "lbfea", long_run(out, "0.5"), err);
  wait_into_run(out, 13);
  pid_t v = solver(orch, "fluid");
  ASSERT_GT(v, 0);
  ASSERT_EQ(::kill(v, SIGSTOP), 0);
  EXPECT_EQ(finish(orch, 20), 4) << slurp(err);
  EXPECT_NE(slurp(err).find("lbfea-fluid stopped answering"), std::string::npos) << slurp(err);
  EXPECT_EQ(summary(out / "solid").value("status", ""), "peer_failure");
  EXPECT_NE(::kill(v, 0), 0);  // ended, not left stopped
  EXPECT_FALSE(segments_of(orch));
}

// Guards: SIGINT to the orchestrator: both checkpoint at the same step, exit 0, status interrupted.
TEST(Orchestrator, InterruptCheckpointsBothAtOneStep) {
  const fs::path out = scratch("int"), err = out.string() + ".stderr";
  pid_t orch = start(kBin / "lbfea", long_run(out), err);
  wait_into_run(out, 14);
  ASSERT_EQ(::kill(orch, SIGINT), 0);
  ASSERT_EQ(finish(orch, 20), 0) << slurp(err);
  EXPECT_EQ(summary(out).value("status", ""), "interrupted");
  auto f = nlohmann::json::parse(slurp(out / "fluid" / "checkpoint.json"));
  auto s = nlohmann::json::parse(slurp(out / "solid" / "checkpoint.json"));
  EXPECT_EQ(f.at("step"), s.at("step"));
  EXPECT_EQ(summary(out / "fluid").value("steps", -1), f.at("step").get<long>());
  EXPECT_FALSE(segments_of(orch));
}

// Guards: a segment left by a crashed earlier run is removed when a new run starts.
TEST(Orchestrator, StaleSegmentIsRemovedAtStart) {
  pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const fs::path stale = "/dev/shm/lbfea-" + std::to_string(dead) + "-0123456789abcdef";
  { std::ofstream(stale) << "left by a crash"; }
  const fs::path out = scratch("stale"), err = out.string() + ".stderr";
  ASSERT_EQ(run({"run", kCase.string(), "--out", out.string(), "--steps", "4", "--quiet"}, err), 0) << slurp(err);
  EXPECT_FALSE(fs::exists(stale));
}

namespace {

std::vector<double> dataset(const fs::path& file, const std::string& name) {
  lbfea::coupling::io::H5Reader r(file);
  return r.read_double(name);
}

}  // namespace

// Guards: the solid replayed alone on the recorded tractions reproduces every recorded surface state.
TEST(Replay, SolidReproducesRecordingBitForBit) {
  const fs::path out = scratch("rec"), err = out.string() + ".stderr";
  ASSERT_EQ(run({"run", kCase.string(), "--out", out.string(), "--steps", "40", "--record", "--quiet"}, err), 0)
      << slurp(err);
  ASSERT_TRUE(fs::exists(out / "coupling.h5"));
  const fs::path rep = scratch("rep-solid");
  ASSERT_EQ(run({"--case", kCase.string(), "--steps", "40", "--replay", (out / "coupling.h5").string(), "--out",
                 rep.string(), "--quiet"},
                err, kBin / "coupling_peer_solid"),
            0)
      << slurp(err);
  EXPECT_NE(slurp(rep / "run.log").find("21 surface states compared"), std::string::npos) << slurp(rep / "run.log");
  EXPECT_EQ(dataset(rep / "state.h5", "x"), dataset(out / "solid" / "state.h5", "x"));
}

// Guards: the fluid replayed alone on the recorded surfaces reproduces every recorded traction message.
TEST(Replay, FluidReproducesRecordingBitForBit) {
  const fs::path out = scratch("rec2"), err = out.string() + ".stderr";
  ASSERT_EQ(run({"run", kCase.string(), "--out", out.string(), "--steps", "40", "--record", "--quiet"}, err), 0)
      << slurp(err);
  const fs::path rep = scratch("rep-fluid");
  ASSERT_EQ(run({"--case", kCase.string(), "--steps", "40", "--replay", (out / "coupling.h5").string(), "--out",
                 rep.string(), "--quiet"},
                err, kBin / "coupling_peer_fluid"),
            0)
      << slurp(err);
  EXPECT_NE(slurp(rep / "run.log").find("20 traction messages compared"), std::string::npos) << slurp(rep / "run.log");
  EXPECT_EQ(dataset(rep / "state.h5", "u"), dataset(out / "fluid" / "state.h5", "u"));
}

// Guards: N steps + restart + N steps equals 2N steps, bit for bit, in both solvers.
TEST(Restart, TwoHalvesEqualTheWhole) {
  const fs::path a = scratch("half"), b = scratch("rest"), whole = scratch("whole"), err = a.string() + ".stderr";
  ASSERT_EQ(run({"run", kCase.string(), "--out", a.string(), "--steps", "40", "--quiet"}, err), 0) << slurp(err);
  ASSERT_EQ(run({"run", kCase.string(), "--out", b.string(), "--steps", "80", "--restart", a.string(), "--quiet"}, err), 0)
      << slurp(err);
  ASSERT_EQ(run({"run", kCase.string(), "--out", whole.string(), "--steps", "80", "--quiet"}, err), 0) << slurp(err);
  EXPECT_EQ(dataset(b / "solid" / "state.h5", "x"), dataset(whole / "solid" / "state.h5", "x"));
  EXPECT_EQ(dataset(b / "solid" / "state.h5", "v"), dataset(whole / "solid" / "state.h5", "v"));
  EXPECT_EQ(dataset(b / "fluid" / "state.h5", "u"), dataset(whole / "fluid" / "state.h5", "u"));
  EXPECT_NE(dataset(a / "solid" / "state.h5", "x"), dataset(whole / "solid" / "state.h5", "x"));
}
