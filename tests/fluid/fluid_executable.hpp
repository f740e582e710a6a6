// bin/lbfea-fluid started as a user would: the fluid tests that run the executable share these.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

namespace lbfea::fluid::test {

inline const std::filesystem::path kFluidBin =
    std::filesystem::path(LBFEA_BINARY_DIR) / "bin" / "lbfea-fluid";
inline const std::filesystem::path kCases = std::filesystem::path(LBFEA_SOURCE_DIR) / "cases";

/// An empty folder for one run's output, under this test process's own temporary folder.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("lbfea_fluid_it_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(d);
  return d;
}

/// Runs bin/lbfea-fluid with `args` (quiet, output discarded); its exit status, -1 if it did not
/// exit.
inline int run_fluid(const std::string& args) {
  const std::string cmd = kFluidBin.string() + " " + args + " --quiet > /dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

inline nlohmann::json summary(const std::filesystem::path& dir) {
  std::ifstream in(dir / "summary.json");
  return nlohmann::json::parse(in);
}

}  // namespace lbfea::fluid::test
