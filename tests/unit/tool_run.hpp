#pragma once
// Running a built tool or service as a process in a test: bounded in time,
// its output captured in a file and read back.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mao::testing {

// An empty directory <tmp>/<prefix>-<name>-<pid>.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / (prefix + "-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Outcome {
  int exit_code;       // -1: killed (e.g. at the bound)
  std::string output;  // stdout and stderr
};

// <program> <args> (a shell command line), killed after bound_s; stdout and
// stderr into `log`.
inline Outcome run_command_logged(const std::string& program, const std::string& args,
                                  const std::filesystem::path& log, int bound_s = 120) {
  const std::string command = "timeout -s KILL " + std::to_string(bound_s) + " " + program + " " + args + " > '" +
                              log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(log)};
}

// MAO_BINARY_DIR/bin/<tool> <args>, as run_command_logged.
inline Outcome run_tool_logged(const std::string& tool, const std::string& args, const std::filesystem::path& log,
                               int bound_s = 120) {
  return run_command_logged(std::string(MAO_BINARY_DIR) + "/bin/" + tool, args, log, bound_s);
}

// The same with the output in <dir>/<tool>.log.
inline Outcome run_tool(const std::string& tool, const std::string& args, const std::filesystem::path& dir) {
  return run_tool_logged(tool, args, dir / (tool + ".log"));
}

}  // namespace mao::testing
