#include "coupling_protocol/run/run.hpp"

#include <csignal>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "coupling_protocol/run/detail/common_options.hpp"
#include "coupling_protocol/units/dimensionless.hpp"

namespace lbfea::coupling {

namespace fs = std::filesystem;

void write_file_atomically(const fs::path& path, const std::string& text) {
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw std::runtime_error("cannot write " + tmp.string());
    os << text;
    os.flush();
    if (!os) throw std::runtime_error("cannot write " + tmp.string() + " (disk full?)");
  }
  fs::rename(tmp, path);
}

namespace {
std::string gib(double bytes) {
  char buf[32];
  if (bytes >= 1024.0 * 1024 * 1024)
    std::snprintf(buf, sizeof buf, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
  else
    std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / (1024.0 * 1024));
  return buf;
}
}  // namespace

void check_disk(const fs::path& dir, const DiskPlan& plan, double reused, Log& log) {
  double total = 0;
  std::string parts;
  for (const auto& [what, bytes] : plan) {
    total += bytes;
    parts += (parts.empty() ? "" : ", ") + what + " " + gib(bytes);
  }
  std::error_code ec;
  const fs::space_info sp = fs::space(dir, ec);
  const double avail = ec ? -1.0 : double(sp.available) + reused;
  log.info("this run will write about " + gib(total) + " into " + dir.string() + " (" + parts +
           ")" + (avail >= 0 ? "; " + gib(avail) + " free there" : ""));
  if (avail >= 0 && total > avail)
    throw InputError(dir.string() + ": this run will write about " + gib(total) + " (" + parts +
                     ") and the disk has " + gib(avail) +
                     " free; free space, raise output.interval, or give another --out");
}

void Log::open(const fs::path& file, std::string prefix) {
  file_.open(file, std::ios::app);
  prefix_ = std::move(prefix);
}

void Log::write(const std::string& level, const std::string& line) {
  std::string text = prefix_ + ": " + (level.empty() ? "" : level + ": ") + line;
  std::cerr << text << '\n';
  if (file_) {
    std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", std::localtime(&now));
    file_ << stamp << ' ' << text << '\n';
    file_.flush();
  }
}
void Log::info(const std::string& line) {
  write("", line);
}
void Log::warn(const std::string& line) {
  write("warning", line);
}

RunFolder::RunFolder(const Case& c, const std::optional<fs::path>& out,
                     const std::string& program) {
  if (out) {
    dir_ = *out;
  } else {
    std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    dir_ = fs::path("runs") / (c.name() + "-" + stamp);
    // Two runs of one case in the same second get distinct folders.
    for (int i = 2; fs::exists(dir_); ++i)
      dir_ = fs::path("runs") / (c.name() + "-" + stamp + "-" + std::to_string(i));
  }
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw InputError("--out " + dir_.string() + ": cannot create the run folder: " + ec.message());
  write_file_atomically(dir_ / "case.resolved.toml", c.resolved_toml());
  log_.open(dir_ / "run.log", program);
}

StatusLine::StatusLine(std::string program, long total_steps, double interval_s, bool enabled)
    : program_(std::move(program)),
      total_(total_steps),
      interval_(interval_s),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void StatusLine::update(long step) {
  last_step_ = step;
  if (!enabled_ || (++calls_ & 15) != 0) return;
  auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  double elapsed = std::chrono::duration<double>(now - start_).count();
  double rate = elapsed > 0 ? double(step - first_step_) / elapsed : 0.0;
  double eta = rate > 0 ? (total_ - step) / rate : 0.0;
  char buf[256], clock[64] = "";
  if (!clock_label_.empty())
    std::snprintf(clock, sizeof clock, "  %s %.4g", clock_label_.c_str(),
                  clock_per_step_ * double(step));
  std::snprintf(buf, sizeof buf, "%s: step %ld/%ld%s  %.1f steps/s  ETA %.0f s%s%s",
                program_.c_str(), step, total_, clock, rate, eta, metric_.empty() ? "" : "  ",
                metric_.c_str());
  std::cerr << buf << std::endl;
}

void StatusLine::set_clock(std::string label, double per_step) {
  clock_label_ = std::move(label);
  clock_per_step_ = per_step;
}

void StatusLine::resume(long step) {
  first_step_ = last_step_ = step;
  start_ = last_ = std::chrono::steady_clock::now();
}

void StatusLine::finish(long step) {
  if (!enabled_) return;
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (elapsed < interval_) return;  // short runs stay quiet
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s: done, %ld steps in %.1f s", program_.c_str(), step, elapsed);
  std::cerr << buf << std::endl;
}

namespace {

std::atomic<bool> g_interrupted{false};
void on_interrupt_signal(int) {
  g_interrupted.store(true);
}

void write_summary(const fs::path& dir, const std::string& status, const std::string& case_name,
                   long steps, double wall, const nlohmann::json& metrics,
                   const std::string& message) {
  nlohmann::json j;
  j["status"] = status;
  j["case"] = case_name;
  j["steps"] = steps;
  j["wall_seconds"] = wall;
  j["metrics"] = metrics.is_null() ? nlohmann::json::object() : metrics;
  if (!message.empty()) j["message"] = message;
  write_file_atomically(dir / "summary.json", j.dump(2) + "\n");
}

}  // namespace

int run_solver_main(int argc, char** argv, SolverInfo info, const RunBody& body) {
  RunOptions opt;
  CLI::App app{info.description, info.program};
  detail::CommonOptions common;
  detail::add_common_options(app, common);
  app.add_flag("--check", opt.check_only, "validate the case and exit");
  app.add_option("--channel", opt.channel,
                 "shared-memory channel from the orchestrator (coupled runs)");
  std::string replay;
  app.add_option("--replay", replay, "drive this solver from recorded or prescribed peer data");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitInput;
  }
  if (common.case_path.empty()) {
    std::cerr << info.program << ": no case file given; usage: " << info.program
              << " CASE.toml [options]\n";
    return kExitInput;
  }
  opt.case_path = common.case_path;
  opt.overrides = common.overrides;
  opt.quiet = common.quiet;
  opt.record = common.record;
  if (!common.out.empty()) opt.out = fs::path(common.out);
  if (common.steps >= 0) {
    opt.steps = common.steps;
    opt.overrides.push_back("run.steps=" + std::to_string(common.steps));
  }
  if (!replay.empty()) opt.replay = fs::path(replay);
  if (!common.restart.empty()) opt.restart = fs::path(common.restart);

  std::optional<Case> c;
  try {
    c = Case::load(opt.case_path, info.schema, opt.overrides);
    if (info.check) info.check(*c);
    units::check_mach(*c);
    c->annotate("units", units::flow_report(*c));
    if (info.annotate) info.annotate(*c);
    // A coupled restart is checked before anything is written: the orchestrator asks each
    // solver to --check its checkpoint (role, case hash, checksum) before it opens the folder.
    if (opt.restart && !(c->file_has_top_level("fluid") && c->file_has_top_level("solid")))
      throw InputError(
          "--restart needs a coupled case (with [fluid] and [solid]): " + c->path().string() +
          " runs one solver alone, which writes no checkpoints; "
          "rerun it from step 0");
    if (opt.restart && opt.check_only && opt.restart->extension() == ".lbck")
      checkpoint::open(
          *opt.restart,
          info.program.ends_with("fluid") ? protocol::Role::Fluid : protocol::Role::Solid,
          checkpoint::case_hash(*c));
  } catch (const InputError& e) {
    std::cerr << e.what() << '\n';
    return kExitInput;
  }
  if (opt.check_only) return kExitOk;

  std::optional<RunFolder> folder;
  try {
    folder.emplace(*c, opt.out, info.program);
  } catch (const std::exception& e) {
    std::cerr << info.program << ": " << e.what() << '\n';
    return kExitInput;
  }
  folder->log().info("case " + c->path().string() + " -> " + folder->dir().string());

  std::signal(SIGINT, on_interrupt_signal);
  std::signal(SIGTERM, on_interrupt_signal);
  const long n_steps = c->table("run").integer("steps");
  StatusLine status(info.program, n_steps, c->table("run").real("status_interval_s"), !opt.quiet);
  RunContext ctx{*c, *folder, n_steps, opt, g_interrupted, status};

  auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::string fail_status;
  int code = kExitOk;
  std::string message;
  long failed_at = -1;
  try {
    RunResult r = body(ctx);
    status.finish(r.steps);
    write_summary(folder->dir(), r.status, c->name(), r.steps, wall(), r.metrics, "");
    folder->log().info("status " + r.status + "; results in " + folder->dir().string());
    return kExitOk;
  } catch (const InputError& e) {
    fail_status = "input_error";
    code = kExitInput;
    message = e.what();
  } catch (const NumericalInstability& e) {
    fail_status = "unstable";
    code = kExitUnstable;
    message = e.what();
    failed_at = e.step();
  } catch (const PeerFailure& e) {
    fail_status = "peer_failure";
    code = kExitPeer;
    message = e.what();
  } catch (const std::exception& e) {
    fail_status = "error";
    code = kExitError;
    message = e.what();
  }
  folder->log().info("error: " + message);
  try {
    write_summary(folder->dir(), fail_status, c->name(),
                  failed_at >= 0 ? failed_at : status.last_step(), wall(), nlohmann::json::object(),
                  message);
  } catch (const std::exception& e) {
    std::cerr << info.program << ": could not write summary.json: " << e.what() << '\n';
  }
  return code;
}

}  // namespace lbfea::coupling
