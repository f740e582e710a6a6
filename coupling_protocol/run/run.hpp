// The run contract shared by every lbfea executable.
//
//  * exit status: 0 done; 2 bad input; 3 numerical instability detected; 4 the other process or the
//    coupling failed; 1 anything else;
//  * every run writes into its folder (default runs/<case>-<timestamp>/): case.resolved.toml (every
//    default filled in), run.log, and summary.json
//    {"status": "ok"|"unstable"|"input_error"|"peer_failure"|"interrupted"|"error",
//     "case": ..., "steps": ..., "wall_seconds": ..., "metrics": {...}};
//  * bad input found before the run starts writes nothing but the error on stderr;
//  * a run longer than a few seconds prints a status line (step, flow time, steps/s, ETA, a key
//    metric) every few seconds, unless --quiet;
//  * a coupled solver logs at start what the run will write and refuses (exit 2) when the disk
//    cannot hold it (check_disk).
//
// A solver's main() is a recipe: build its Schema, then hand a RunBody to run_solver_main(), which
// parses the command line, validates the case, creates the folder, runs the body, and turns what
// the body returns or throws into summary.json and the exit status.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/errors/errors.hpp"

namespace lbfea::coupling {

/// Command-line options every executable shares.
struct RunOptions {
  std::filesystem::path case_path;
  std::vector<std::string> overrides;        ///< --set section.key=value (repeatable)
  std::optional<std::filesystem::path> out;  ///< --out DIR
  std::optional<long> steps;                 ///< --steps N (overrides run.steps)
  bool quiet = false;                        ///< --quiet: no status line
  bool check_only = false;  ///< --check: validate the case, print nothing on success, exit
  // Coupled-mode options (owned by the protocol; a standalone run leaves them empty):
  std::string channel;  ///< --channel NAME: shared-memory segment from the orchestrator
  std::optional<std::filesystem::path> replay;  ///< --replay FILE: recorded or prescribed peer data
  std::optional<std::filesystem::path> restart;  ///< --restart RUN: continue from RUN's checkpoint
  bool record = false;  ///< --record: write exchanged messages to coupling.h5
};

/// Writes lines to run.log and to stderr (with a prefix naming the executable).
class Log {
 public:
  Log() = default;
  void open(const std::filesystem::path& file, std::string prefix);
  void info(const std::string& line);
  void warn(const std::string& line);

 private:
  void write(const std::string& level, const std::string& line);
  std::ofstream file_;
  std::string prefix_;
};

/// The output folder of one run.
class RunFolder {
 public:
  /// Creates `out` (or runs/<case>-<timestamp>/), writes case.resolved.toml, opens run.log.
  RunFolder(const Case& c, const std::optional<std::filesystem::path>& out,
            const std::string& program);
  const std::filesystem::path& dir() const { return dir_; }
  Log& log() { return log_; }

 private:
  std::filesystem::path dir_;
  Log log_;
};

/// Writes `text` to `path` through a temporary file and a rename: a crash never leaves half a file.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// What a run will write into its folder, by kind (e.g. {"fields", 2e9}, {"checkpoints", 6e8}).
using DiskPlan = std::vector<std::pair<std::string, double>>;
/// Logs the plan and throws InputError (exit 2) when the file system holding `dir` has less free
/// space than it needs (files the run will overwrite, `reused` bytes, count as free).
void check_disk(const std::filesystem::path& dir, const DiskPlan& plan, double reused, Log& log);

/// Prints "step 1200/10000  gammadot t 3.6  3400 steps/s  ETA 2.6 s  D 0.021" every `interval_s`
/// seconds (stderr): the step, the flow's time (set_clock; none by default), the rate, the time
/// left and the latest key metric (set_metric; none by default).
class StatusLine {
 public:
  StatusLine(std::string program, long total_steps, double interval_s = 3.0, bool enabled = true);
  void update(long step);  ///< cheap: reads the clock only every few calls
  /// A restarted run: the rate and the ETA count from `step`.
  void resume(long step);
  /// Shows `label` = step * per_step (e.g. "gammadot t" with the shear rate, "t [s]" with dt_s).
  void set_clock(std::string label, double per_step);
  /// The latest key metric as it should read (e.g. "D 0.0213"); cheap to call every step.
  void set_metric(std::string text) { metric_ = std::move(text); }
  bool wants_metric() const { return enabled_; }
  void finish(long step);
  long last_step() const { return last_step_; }  ///< the last step passed to update()

 private:
  long last_step_ = 0, first_step_ = 0;
  std::string program_, clock_label_, metric_;
  double clock_per_step_ = 0.0;
  long total_;
  double interval_;
  bool enabled_;
  long calls_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

/// What a run body hands back.
struct RunResult {
  long steps = 0;             ///< steps done
  std::string status = "ok";  ///< "ok" or "interrupted"
  nlohmann::json metrics = nlohmann::json::object();
};

/// What a run body gets.
struct RunContext {
  const Case& c;
  RunFolder& folder;
  long steps;  ///< run.steps, or --steps
  const RunOptions& options;
  const std::atomic<bool>&
      interrupted;  ///< set by SIGINT/SIGTERM: finish the step, return "interrupted"
  StatusLine& status;
};

using RunBody = std::function<RunResult(RunContext&)>;

struct SolverInfo {
  std::string program;      ///< "lbfea-fluid"
  std::string description;  ///< one line for --help
  Schema schema;
  /// Extra cross-key checks after schema validation; throw via CaseTable::fail.
  std::function<void(const Case&)> check;
  /// Optional: adds what the solver derives to the resolved case (Case::annotate), after the
  /// checks; the [units] scales, Mach number and shear rate are added for every solver.
  std::function<void(Case&)> annotate = {};
};

/// The standard main(): parse, validate, build the folder, run, report. Returns the exit status.
/// An exception from the body becomes summary.json's status and the exit code:
///   InputError -> input_error/2, NumericalInstability -> unstable/3, PeerFailure ->
///   peer_failure/4, anything else -> error/1. The body is responsible for writing its last good
///   state before it throws NumericalInstability.
int run_solver_main(int argc, char** argv, SolverInfo info, const RunBody& body);

}  // namespace lbfea::coupling
