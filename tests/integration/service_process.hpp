#pragma once
// Starts a built mao service as a child process for integration tests, with
// its output in a log file, and stops it (SIGTERM, then SIGKILL after a
// grace period) when the object goes away: no test leaves a process behind.
// Every child also runs under timeout(1) as a last bound if the test dies.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace mao::testing {

inline std::string loopback_config_uri() {
  return "file://" + std::string(MAO_SOURCE_DIR) + "/deploy/cyclonedds-loopback.xml";
}

// Points this process and its children at the loopback-only configuration.
inline void use_loopback_dds() { ::setenv("CYCLONEDDS_URI", loopback_config_uri().c_str(), 1); }

class ServiceProcess {
 public:
  // `binary`: a name in MAO_BINARY_DIR/bin, or an absolute path.
  // `wrapper` runs before timeout(1), e.g. {"ip", "netns", "exec", NS, "env", "VAR=..."}:
  // each execs the next, so the process started is still the one stopped.
  ServiceProcess(const std::string& binary, std::vector<std::string> args, const std::filesystem::path& log,
                 int bound_s = 120, std::vector<std::string> wrapper = {})
      : name_(binary), log_(log) {
    std::vector<std::string> argv = std::move(wrapper);
    for (std::string a : {std::string("timeout"), std::string("-s"), std::string("KILL"), std::to_string(bound_s),
                          binary.front() == '/' ? binary : std::string(MAO_BINARY_DIR) + "/bin/" + binary}) {
      argv.push_back(std::move(a));
    }
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> c_argv;
    for (auto& a : argv) c_argv.push_back(a.data());
    c_argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = posix_spawnp(&pid_, c_argv[0], &actions, nullptr, c_argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw std::runtime_error("cannot start " + binary);
  }
  ~ServiceProcess() { stop(); }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  // SIGTERM (timeout(1) forwards it), wait up to 5 s, then SIGKILL. Returns
  // the exit status (-1 if killed or already stopped).
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    pid_ = 0;
    return -1;
  }
  // Waits up to `timeout` for the process to end by itself. Its exit status,
  // or -1 when it was killed by a signal, or was still running (then stopped).
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0 && std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop();
    return -1;
  }
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = 0;
      return false;
    }
    return true;
  }
  const std::filesystem::path& log() const noexcept { return log_; }
  // The service's own pid (the child of timeout(1)); 0 if not (yet) found.
  pid_t service_pid() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/task/" + std::to_string(pid_) + "/children");
    pid_t child = 0;
    in >> child;
    return child;
  }

 private:
  std::string name_;
  std::filesystem::path log_;
  pid_t pid_ = 0;
};

// The five services of the simulated loop as processes, each with `args`
// (the player also with the paper scenario, looped), logs in `logs`, each
// bounded to `bound_s`.
inline std::vector<std::unique_ptr<ServiceProcess>> start_loop(const std::vector<std::string>& args,
                                                               const std::filesystem::path& logs, int bound_s) {
  std::vector<std::unique_ptr<ServiceProcess>> procs;
  for (const char* s : {"mao-homology", "mao-actuator", "mao-controller", "mao-sensor-bridge"}) {
    procs.push_back(std::make_unique<ServiceProcess>(s, args, logs / (std::string(s) + ".log"), bound_s));
  }
  auto player_args = args;
  player_args.insert(player_args.end(), {"--scenario", "paper", "--loop"});
  procs.push_back(std::make_unique<ServiceProcess>("mao-scenario-player", player_args, logs / "player.log", bound_s));
  return procs;
}

}  // namespace mao::testing
