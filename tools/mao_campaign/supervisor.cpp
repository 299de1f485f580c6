#include "supervisor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mao::campaign {

Supervisor::~Supervisor() { stop_all(); }

pid_t spawn(const std::string& label, std::vector<std::string> argv, const std::filesystem::path& log, bool append) {
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC) | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + log.string() + ": " + std::strerror(errno));
  std::vector<char*> c_argv;
  for (auto& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  // Descriptors beyond 0-2 the child must not inherit (Cyclone's sockets,
  // other children's logs): closed in the child by close_range, or one by
  // one up to the limit taken here (getrlimit is not async-signal-safe).
  rlimit files{};
  const unsigned max_fd = ::getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur != RLIM_INFINITY
                              ? static_cast<unsigned>(std::min<rlim_t>(files.rlim_cur, 1u << 20))
                              : 1u << 16;
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd);
    throw std::runtime_error("cannot fork for " + label + ": " + std::strerror(errno));
  }
  if (pid == 0) {
    // The child: async-signal-safe calls only until exec.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the runner died before prctl
    ::setpgid(0, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (::close_range(3, ~0U, 0) != 0) {
      for (unsigned f = 3; f < max_fd; ++f) ::close(static_cast<int>(f));
    }
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::execv(c_argv[0], c_argv.data());
    ::_exit(127);
  }
  ::close(fd);
  return pid;
}

CommandResult run_to_end(const std::vector<std::string>& argv, const std::filesystem::path& log,
                         std::chrono::milliseconds timeout) {
  std::error_code ec;
  const auto before = std::filesystem::exists(log, ec) ? std::filesystem::file_size(log, ec) : 0;
  const pid_t pid = spawn(argv.front(), argv, log, true);
  CommandResult r;
  const auto end = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) {
      r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
    if (std::chrono::steady_clock::now() >= end) {
      ::kill(-pid, SIGKILL);  // its process group: a script's own children too
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::ifstream in(log);
  in.seekg(static_cast<std::streamoff>(before));
  std::ostringstream text;
  text << in.rdbuf();
  r.output = text.str();
  return r;
}

std::size_t Supervisor::start(const std::string& label, const std::string& component, std::vector<std::string> argv,
                              const std::filesystem::path& log, bool ends_by_itself) {
  const pid_t pid = spawn(label, argv, log, false);
  Child c;
  c.end.label = label;
  c.end.component = component;
  c.end.pid = pid;
  c.end.ends_by_itself = ends_by_itself;
  c.running = true;
  c.log = log;
  c.argv = std::move(argv);
  children_.push_back(std::move(c));
  return children_.size() - 1;
}

void Supervisor::reaped(Child& c, int status, bool by_runner) {
  c.running = false;
  c.stopped_by_signal = false;
  c.end.exited = !by_runner;
  if (WIFEXITED(status)) {
    c.end.exit_code = WEXITSTATUS(status);
    c.end.signal = 0;
  } else if (WIFSIGNALED(status)) {
    c.end.exit_code = -1;
    c.end.signal = WTERMSIG(status);
  }
}

void Supervisor::poll() {
  for (auto& c : children_) {
    if (!c.running) continue;
    int status = 0;
    if (::waitpid(static_cast<pid_t>(c.end.pid), &status, WNOHANG) == c.end.pid) reaped(c, status, false);
  }
}

void Supervisor::kill_now(std::size_t index) {
  auto& c = children_.at(index);
  if (!c.running) return;
  ::kill(static_cast<pid_t>(c.end.pid), SIGKILL);
  int status = 0;
  ::waitpid(static_cast<pid_t>(c.end.pid), &status, 0);
  reaped(c, status, true);
  c.end.killed_by_fault = true;
}

void Supervisor::pause(std::size_t index) {
  auto& c = children_.at(index);
  if (!c.running) return;
  ::kill(static_cast<pid_t>(c.end.pid), SIGSTOP);
  c.stopped_by_signal = true;
}

void Supervisor::resume(std::size_t index) {
  auto& c = children_.at(index);
  if (!c.running) return;
  ::kill(static_cast<pid_t>(c.end.pid), SIGCONT);
  c.stopped_by_signal = false;
}

int Supervisor::stop(std::size_t index, std::chrono::milliseconds grace) {
  auto& c = children_.at(index);
  if (!c.running) return c.end.exit_code;
  const auto pid = static_cast<pid_t>(c.end.pid);
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == pid) {  // it ended by itself meanwhile
    reaped(c, status, false);
    return c.end.exit_code;
  }
  ::kill(pid, SIGCONT);
  ::kill(pid, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + grace;
  while (std::chrono::steady_clock::now() < until) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      reaped(c, status, true);
      return c.end.exit_code;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  reaped(c, status, true);
  return c.end.exit_code;
}

void Supervisor::stop_all() {
  for (std::size_t i = children_.size(); i-- > 0;) {
    if (children_[i].running) stop(i);
  }
}

std::vector<ProcessEnd> Supervisor::ends() const {
  std::vector<ProcessEnd> out;
  for (const auto& c : children_) out.push_back(c.end);
  return out;
}

}  // namespace mao::campaign
