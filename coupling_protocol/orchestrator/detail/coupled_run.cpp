#include "coupled_run.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>
#include "coupling_protocol/run/detail/common_options.hpp"
#include "coupling_protocol/units/dimensionless.hpp"

#include "coupling_protocol/channel/segment.hpp"
#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/run/run.hpp"

namespace fs = std::filesystem;

namespace lbfea::coupling::orchestrator {

namespace {

using protocol::Role;

volatile std::sig_atomic_t g_signals = 0;
void on_orchestrator_signal(int) {
  g_signals = g_signals + 1;
}

fs::path self_dir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

fs::path solver_path(const std::string& option, const char* env, const char* name) {
  if (!option.empty()) return option;
  if (const char* e = std::getenv(env); e != nullptr && *e != '\0') return e;
  return self_dir() / name;
}

struct Child {
  Role role;
  std::string program;
  pid_t pid = -1;
  int err_fd = -1;
  std::string partial;
  std::deque<std::string> tail;
  bool running = false;
  int status = 0;
  std::chrono::steady_clock::time_point exited_at;
  bool killed_by_us = false;
};

pid_t spawn(const fs::path& exe, const std::vector<std::string>& args, int* err_fd) {
  int fds[2] = {-1, -1};
  if (err_fd != nullptr && ::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  const pid_t parent = ::getpid();
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    ::setpgid(0, 0);  // a Ctrl-C reaches the orchestrator only; it stops both solvers at one step
    // An orchestrator killed outright (kill -9) interrupts its solvers: they checkpoint and stop.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(kExitError);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    if (err_fd != nullptr) ::dup2(fds[1], 2);
    ::setenv("OMP_WAIT_POLICY", "PASSIVE",
             1);  // a solver waiting for its peer must not spin its threads
    std::vector<std::string> all{exe.string()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> cargs;
    for (auto& a : all) cargs.push_back(a.data());
    cargs.push_back(nullptr);
    ::execv(exe.c_str(), cargs.data());
    std::fprintf(stderr, "lbfea: cannot start %s: %s (build it, or give --fluid-exe/--solid-exe)\n",
                 exe.c_str(), std::strerror(errno));
    ::_exit(kExitError);
  }
  if (err_fd != nullptr) {
    ::close(fds[1]);
    ::fcntl(fds[0], F_SETFL,
            ::fcntl(fds[0], F_GETFL) | O_NONBLOCK);  // a stopped child must not block us
    *err_fd = fds[0];
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

std::string describe(int st) {
  if (WIFSIGNALED(st))
    return std::string("killed by signal ") + std::to_string(WTERMSIG(st)) + " (" +
           strsignal(WTERMSIG(st)) + ")";
  return "exit status " + std::to_string(WEXITSTATUS(st));
}

void pump(Child& c, bool final) {
  if (c.err_fd < 0) return;
  char buf[4096];
  for (;;) {
    ssize_t n = ::read(c.err_fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0 || final) {
        ::close(c.err_fd);
        c.err_fd = -1;
      }
      break;
    }
    c.partial.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = c.partial.find('\n')) != std::string::npos) {
      std::string line = c.partial.substr(0, nl);
      c.partial.erase(0, nl + 1);
      std::cerr << line << '\n';
      c.tail.push_back(line);
      if (c.tail.size() > 20) c.tail.pop_front();
    }
    if (!final) break;
  }
  if (final && !c.partial.empty()) {
    std::cerr << c.partial << '\n';
    c.tail.push_back(c.partial);
    c.partial.clear();
  }
}

std::optional<nlohmann::json> read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// Top-level resolved case: ours ([coupling], [run], ...) followed by the solvers' own sections.
void combine_resolved(const fs::path& dir) {
  std::ifstream top(dir / "case.resolved.toml");
  std::stringstream text;
  text << top.rdbuf();
  for (const char* role : {"fluid", "solid"}) {
    std::ifstream in(dir / role / "case.resolved.toml");
    std::string line;
    bool keep = false;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '[') {
        std::string name = line.substr(line.find_first_not_of("["), std::string::npos);
        keep = name.rfind(role, 0) == 0;
        if (keep) text << '\n';
      }
      if (keep) text << line << '\n';
    }
  }
  write_file_atomically(dir / "case.resolved.toml", text.str());
}

/// --restart RUN: the files each solver continues from. A run continues in RUN itself (so --out,
/// if given, must name RUN) and keeps no recording across the restart.
std::pair<fs::path, fs::path> plan_restart(const Case& c, const std::string& restart,
                                           std::string& out, bool record) {
  if (record)
    throw InputError("--restart " + restart +
                     " with --record: a recording cannot continue across a restart; drop --record");
  if (!out.empty() && fs::weakly_canonical(out) != fs::weakly_canonical(restart))
    throw InputError("--restart " + restart + " --out " + out +
                     ": a coupled run continues in its own folder; drop --out");
  out = restart;
  auto pair = checkpoint::restart_pair(restart);
  const std::int64_t at = checkpoint::peek(pair.first).step,
                     steps = c.table("run").integer("steps");
  if (at > steps)
    throw InputError("--restart " + restart + ": its checkpoints are at step " +
                     std::to_string(at) + ", beyond run.steps = " + std::to_string(steps) +
                     "; give --steps " + std::to_string(at) + " or more");
  return pair;
}

/// The command line of `lbfea run` / `lbfea check`: the case, the overrides, the solvers and the
/// arguments both solvers get.
struct Invocation {
  std::string verb;
  coupling::detail::CommonOptions o;
  fs::path fluid_bin, solid_bin;
  std::vector<std::string> common;  ///< --case, --set ..., --steps for both solvers
};

/// Parses argv into `inv`; an exit code when the parse ends the command (help, a bad option).
std::optional<int> parse_invocation(int argc, char** argv, Invocation& inv) {
  inv.verb = argv[1];
  CLI::App app{"lbfea: run a coupled fluid-solid case", "lbfea " + inv.verb};
  coupling::detail::add_common_options(app, inv.o);
  std::string fluid_exe, solid_exe;
  app.add_option("--fluid-exe", fluid_exe,
                 "fluid solver executable (default: $LBFEA_FLUID_EXE or lbfea-fluid beside lbfea)");
  app.add_option("--solid-exe", solid_exe,
                 "solid solver executable (default: $LBFEA_SOLID_EXE or lbfea-solid beside lbfea)");
  try {
    app.parse(argc - 1, argv + 1);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitInput;
  }
  inv.fluid_bin = solver_path(fluid_exe, "LBFEA_FLUID_EXE", "lbfea-fluid");
  inv.solid_bin = solver_path(solid_exe, "LBFEA_SOLID_EXE", "lbfea-solid");
  inv.common = {"--case", inv.o.case_path};
  for (const auto& o : inv.o.overrides) inv.common.insert(inv.common.end(), {"--set", o});
  if (inv.o.steps >= 0) {
    inv.common.insert(inv.common.end(), {"--steps", std::to_string(inv.o.steps)});
    inv.o.overrides.push_back("run.steps=" + std::to_string(inv.o.steps));
  }
  return std::nullopt;
}

/// The case as the orchestrator reads it, and the checkpoints a --restart resumes from.
struct CheckedCase {
  Case c;
  std::pair<fs::path, fs::path> restart_from;  ///< fluid's, solid's
};

/// Validates everything before anything runs: the orchestrator's sections here, the solvers'
/// sections (and their checkpoints on --restart) by the solvers' --check. An exit code on failure.
std::variant<CheckedCase, int> check_case(Invocation& inv) {
  Schema schema = Schema::with_common_sections();
  protocol::add_coupling_section(schema);
  contact::add_contact_section(schema);
  schema.foreign("fluid").foreign("solid");
  std::optional<CheckedCase> checked;
  try {
    Case c = Case::load(inv.o.case_path, schema, inv.o.overrides);
    protocol::check_coupling(c);
    c.annotate("units", units::flow_report(c));  // the fluid's --check applies max_mach
    std::pair<fs::path, fs::path> from;
    if (!inv.o.restart.empty()) from = plan_restart(c, inv.o.restart, inv.o.out, inv.o.record);
    checked.emplace(CheckedCase{std::move(c), from});
  } catch (const InputError& e) {
    std::cerr << e.what() << '\n';
    return kExitInput;
  }
  for (const bool fluid : {true, false}) {
    auto args = inv.common;
    args.push_back("--check");
    if (!inv.o.restart.empty())  // each solver checks its checkpoint before anything is written
      args.insert(args.end(),
                  {"--restart",
                   (fluid ? checked->restart_from.first : checked->restart_from.second).string()});
    const int code = wait_exit(spawn(fluid ? inv.fluid_bin : inv.solid_bin, args, nullptr));
    if (code != kExitOk) return code == kExitInput ? kExitInput : kExitError;
  }
  return std::move(*checked);
}

/// The shared-memory channel for the two solvers, its slots sized from the case (InputError-free:
/// a failure to create it is the machine's, exit kExitError with the reason on stderr).
std::optional<channel::Segment> open_channel(const Case& c, Log& log) {
  for (const auto& name : channel::remove_stale_segments())
    log.info("removed stale shared-memory segment /dev/shm/" + name + " of a run that is gone");
  const protocol::CouplingConfig cfg = protocol::read_coupling(c);
  // Slots: from the synthetic scene, or coupling.slot_mib; a real scene's surface is known to the
  // solid only, so it gets the default size, and a message that does not fit names
  // coupling.slot_mib.
  const std::size_t fluid_bytes = protocol::slot_bytes(cfg, Role::Fluid);
  const std::size_t solid_bytes = protocol::slot_bytes(cfg, Role::Solid);
  if (!cfg.synthetic && cfg.slot_mib <= 0)
    log.info("coupling slots sized by default (" +
             std::to_string(static_cast<int>(protocol::kDefaultSlotMib)) +
             " MiB each); set coupling.slot_mib for larger scenes");
  std::optional<channel::Segment> seg;
  try {
    seg.emplace(channel::Segment::create(channel::unique_segment_name(), fluid_bytes, solid_bytes,
                                         protocol::scene_hash(cfg)));
  } catch (const std::exception& e) {
    std::cerr << "lbfea: " << e.what() << '\n';
    return std::nullopt;
  }
  log.info("channel /dev/shm/" + seg->name() + " (" +
           std::to_string((fluid_bytes + solid_bytes) >> 10) + " KiB)");
  return seg;
}

/// The two solver processes and what became of them.
struct Solvers {
  std::vector<Child> kids;
  std::string start_error;  ///< set when one could not be started
  Child* first_failed = nullptr;
};

/// Starts both solvers on the channel, each writing into its part of the run folder `dir`.
Solvers start_solvers(const Invocation& inv, const CheckedCase& cc, const fs::path& dir,
                      channel::Segment& seg) {
  Solvers s;
  s.kids.resize(2);
  s.kids[0].role = Role::Fluid;
  s.kids[0].program = "lbfea-fluid";
  s.kids[1].role = Role::Solid;
  s.kids[1].program = "lbfea-solid";
  for (auto& k : s.kids) {
    const bool fluid = k.role == Role::Fluid;
    auto args = inv.common;
    args.insert(args.end(),
                {"--channel", seg.name(), "--out", (dir / (fluid ? "fluid" : "solid")).string()});
    // The solid prints the status line: it knows the particles' key metric (D, speed).
    if (inv.o.quiet || fluid) args.push_back("--quiet");
    if (inv.o.record && !fluid) args.push_back("--record");
    if (!inv.o.restart.empty())
      args.insert(args.end(),
                  {"--restart", (fluid ? cc.restart_from.first : cc.restart_from.second).string()});
    try {
      k.pid = spawn(fluid ? inv.fluid_bin : inv.solid_bin, args, &k.err_fd);
      k.running = true;
      seg.set_pid(k.role, static_cast<int>(k.pid));
    } catch (const std::exception& e) {
      s.start_error = e.what();
    }
  }
  return s;
}

/// Relays the solvers' stderr and reaps them until both have gone. On the first failure it aborts
/// the channel and ends the survivor after a grace period; a first interrupt asks both for a
/// checkpoint and a stop, a second aborts.
void supervise(Solvers& s, channel::Segment& seg, Log& log) {
  std::vector<Child>& kids = s.kids;
  int requests = 0;
  std::optional<std::chrono::steady_clock::time_point> kill_at;
  if (!s.start_error.empty()) {
    seg.raise_abort("the orchestrator could not start both solvers: " + s.start_error);
    kill_at = std::chrono::steady_clock::now();
  }
  while (kids[0].running || kids[1].running) {
    pollfd fds[2];
    int n = 0;
    for (auto& k : kids)
      if (k.err_fd >= 0) fds[n++] = pollfd{k.err_fd, POLLIN, 0};
    ::poll(fds, static_cast<nfds_t>(n), 20);
    for (auto& k : kids) pump(k, false);
    if (g_signals > requests) {
      requests = g_signals;
      if (requests == 1) {
        log.info(
            "interrupted: asking both solvers to checkpoint at the same step and stop (again to "
            "abort)");
        seg.add_request(protocol::kStop | protocol::kCheckpoint);
        seg.wake_all();
      } else {
        seg.raise_abort("interrupted twice: aborting without a checkpoint");
        kill_at = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      }
    }
    for (auto& k : kids) {
      if (!k.running) continue;
      int st = 0;
      if (::waitpid(k.pid, &st, WNOHANG) != k.pid) continue;
      k.running = false;
      k.status = st;
      k.exited_at = std::chrono::steady_clock::now();
      const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      if (!ok && s.first_failed == nullptr) {
        s.first_failed = &k;
        seg.raise_abort("the " + std::string(protocol::to_string(k.role)) + " solver ended (" +
                        describe(st) + ")");
        kill_at = std::chrono::steady_clock::now() + std::chrono::seconds(3);
      }
    }
    if (kill_at && std::chrono::steady_clock::now() >= *kill_at)
      for (auto& k : kids)
        if (k.running && !k.killed_by_us) {
          log.info(k.program + " (pid " + std::to_string(k.pid) +
                   ") did not stop after the abort; killing it");
          ::kill(k.pid, SIGKILL);
          k.killed_by_us = true;
        }
  }
  for (auto& k : kids) pump(k, true);
}

/// Who failed, judged once both have gone (the order in which they are reaped is a race): a
/// solver that died or exited with its own error (not a peer failure, not killed by us) is the
/// culprit, the earliest such; otherwise one we had to kill after the abort hung; otherwise (both
/// report each other, e.g. a handshake mismatch) the first to go. Returns the exit code and adds
/// status, failed and message to `summary`; prints the culprit's last stderr lines.
int judge_failure(Solvers& s, nlohmann::json& summary, Log& log) {
  auto own_failure = [](const Child& k) {
    if (k.killed_by_us) return false;
    if (WIFSIGNALED(k.status)) return true;
    return WIFEXITED(k.status) && WEXITSTATUS(k.status) != kExitOk &&
           WEXITSTATUS(k.status) != kExitPeer;
  };
  std::vector<Child*> by_exit{&s.kids[0], &s.kids[1]};
  std::sort(by_exit.begin(), by_exit.end(),
            [](const Child* a, const Child* b) { return a->exited_at < b->exited_at; });
  Child* culprit = nullptr;
  std::string why;
  int code = kExitOk;
  for (Child* k : by_exit)
    if (culprit == nullptr && k->pid > 0 && own_failure(*k)) culprit = k;
  if (culprit != nullptr) {
    why = culprit->program + " failed (" + describe(culprit->status) + ")";
    code = WIFEXITED(culprit->status) ? WEXITSTATUS(culprit->status) : kExitPeer;
  } else if (s.first_failed != nullptr) {
    Child& other = s.kids[s.first_failed == &s.kids[0] ? 1 : 0];
    if (other.killed_by_us) {
      culprit = &other;
      why = other.program + " stopped answering (hung or stopped) and was ended; " +
            s.first_failed->program + " reported it (" + describe(s.first_failed->status) + ")";
    } else {
      culprit = s.first_failed;
      why = culprit->program + " failed (" + describe(culprit->status) + ")";
    }
    code = kExitPeer;
  } else {
    why = s.start_error;
  }
  if (code == kExitOk) code = kExitPeer;
  summary["status"] = code == kExitInput      ? "input_error"
                      : code == kExitUnstable ? "unstable"
                      : code == kExitPeer     ? "peer_failure"
                                              : "error";
  std::cerr << "lbfea: " << why << '\n';
  if (culprit != nullptr) {
    summary["failed"] = culprit->program;
    std::cerr << "lbfea: last lines of " << culprit->program << "'s stderr:\n";
    for (const auto& l : culprit->tail) std::cerr << "  | " << l << '\n';
    if (culprit->tail.empty()) std::cerr << "  | (nothing)\n";
  }
  summary["message"] = why;
  log.info("error: " + why);
  return code;
}

/// The run's summary.json: both solvers' metrics, the steps both completed, the status.
nlohmann::json gather_summary(const Case& c, const fs::path& dir, double wall) {
  nlohmann::json summary;
  summary["case"] = c.name();
  summary["wall_seconds"] = wall;
  summary["metrics"] = nlohmann::json::object();
  long done_steps = -1;
  summary["status"] = "ok";
  for (const Role role : {Role::Fluid, Role::Solid}) {
    auto j = read_json(dir / protocol::to_string(role) / "summary.json");
    if (!j) continue;
    summary["metrics"][protocol::to_string(role)] = (*j)["metrics"];
    const long s = j->value("steps", 0L);
    done_steps = done_steps < 0 ? s : std::min(done_steps, s);
    if (j->value("status", "") == "interrupted") summary["status"] = "interrupted";
  }
  summary["steps"] = std::max(done_steps, 0L);
  return summary;
}

/// The recording (head and blocks) moves to the run folder, also after a failure: the blocks
/// completed before it stay readable.
void move_recording(const fs::path& dir, Log& log) {
  if (!fs::exists(dir / "solid" / "coupling.h5")) return;
  std::error_code ec;
  fs::rename(dir / "solid" / "coupling.h5", dir / "coupling.h5", ec);
  if (fs::exists(dir / "solid" / "coupling.blocks")) {
    fs::remove_all(dir / "coupling.blocks", ec);
    fs::rename(dir / "solid" / "coupling.blocks", dir / "coupling.blocks", ec);
  }
  if (ec) log.info("could not move the recording to " + dir.string() + ": " + ec.message());
}

}  // namespace

int run_coupled(int argc, char** argv) {
  Invocation inv;
  if (const auto code = parse_invocation(argc, argv, inv)) return *code;
  auto checked = check_case(inv);
  if (const int* code = std::get_if<int>(&checked)) return *code;
  const CheckedCase& cc = std::get<CheckedCase>(checked);
  if (inv.verb == "check") return kExitOk;

  std::optional<RunFolder> folder;
  try {
    folder.emplace(cc.c, inv.o.out.empty() ? std::optional<fs::path>() : fs::path(inv.o.out),
                   "lbfea");
  } catch (const std::exception& e) {
    std::cerr << "lbfea: " << e.what() << '\n';
    return kExitInput;
  }
  const fs::path dir = folder->dir();
  Log& log = folder->log();
  std::optional<channel::Segment> seg = open_channel(cc.c, log);
  if (!seg) return kExitError;

  std::signal(SIGINT, on_orchestrator_signal);
  std::signal(SIGTERM, on_orchestrator_signal);
  std::signal(SIGPIPE, SIG_IGN);
  const auto t0 = std::chrono::steady_clock::now();
  Solvers solvers = start_solvers(inv, cc, dir, *seg);
  supervise(solvers, *seg, log);
  seg->remove();
  seg.reset();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json summary = gather_summary(cc.c, dir, wall);
  int code = kExitOk;
  if (!solvers.start_error.empty() || solvers.first_failed != nullptr)
    code = judge_failure(solvers, summary, log);
  if (inv.o.record) move_recording(dir, log);
  try {
    combine_resolved(dir);
    write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "lbfea: could not write " << (dir / "summary.json") << ": " << e.what() << '\n';
  }
  log.info("status " + summary["status"].get<std::string>() + "; results in " + dir.string());
  return code;
}

}  // namespace lbfea::coupling::orchestrator
