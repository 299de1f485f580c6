#pragma once
// The processes of one campaign scenario: started, signalled, stopped and
// reaped by one owner, so that none outlives the runner.
//
// - Each child runs in its own process group (a Ctrl-C at the terminal
//   reaches the runner only, which then stops the children in order) and
//   with PR_SET_PDEATHSIG = SIGKILL: if the runner itself dies (even by
//   kill -9), the kernel kills every child.
// - A child inherits stdin and its log as stdout and stderr, nothing else:
//   every other descriptor of the runner (Cyclone's sockets, its files) is
//   closed in the child before exec.
// - stop(): SIGCONT (a stopped child cannot act on SIGTERM), SIGTERM, up to
//   `grace` for it to exit, then SIGKILL; the exit status is kept.
// - poll() reaps children that ended by themselves (a crash, or the scenario
//   player at the scenario's end) and records how.
// - stop_all() (also the destructor) stops every child still running,
//   newest first.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "campaign_record.hpp"

namespace mao::campaign {

// Starts argv (argv[0] a path) as every process of the runner starts: in
// its own process group, PR_SET_PDEATHSIG = SIGKILL, stdin and `log`
// (truncated, or appended to) as stdout and stderr and no other descriptor,
// signals at their defaults. Returns its pid; throws std::runtime_error
// naming `label` when it cannot start. The caller reaps it.
pid_t spawn(const std::string& label, std::vector<std::string> argv, const std::filesystem::path& log, bool append);

// A command run to its end (mao-site generate, hosts-netns.sh): spawned as
// above, its log appended to, at most `timeout` (then its process group is
// killed). exit_code -1: ended by a signal or timed out; output: what it
// wrote into the log in this run.
struct CommandResult {
  int exit_code = -1;
  std::string output;
};
CommandResult run_to_end(const std::vector<std::string>& argv, const std::filesystem::path& log,
                         std::chrono::milliseconds timeout);

struct Child {
  ProcessEnd end;  // label, component, pid and, once it ended, how
  bool running = false;
  bool stopped_by_signal = false;  // SIGSTOP in effect
  std::filesystem::path log;
  std::vector<std::string> argv;
};

class Supervisor {
 public:
  Supervisor() = default;
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Starts `argv` (argv[0] a path) with stdout and stderr into `log`;
  // returns its index. Throws std::runtime_error when it cannot start.
  std::size_t start(const std::string& label, const std::string& component, std::vector<std::string> argv,
                    const std::filesystem::path& log, bool ends_by_itself = false);
  void poll();
  // SIGKILL now (the runner's fault: marked killed_by_fault), reaped.
  void kill_now(std::size_t index);
  void pause(std::size_t index);   // SIGSTOP
  void resume(std::size_t index);  // SIGCONT
  // Returns the exit code (-1: ended by a signal).
  int stop(std::size_t index, std::chrono::milliseconds grace = std::chrono::milliseconds(5000));
  void stop_all();

  Child& child(std::size_t index) { return children_.at(index); }
  const std::vector<Child>& children() const { return children_; }
  std::vector<ProcessEnd> ends() const;

 private:
  void reaped(Child& c, int status, bool by_runner);
  std::vector<Child> children_;
};

}  // namespace mao::campaign
