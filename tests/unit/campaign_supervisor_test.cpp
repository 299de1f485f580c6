// mao-campaign's Supervisor: a child it starts inherits descriptors 0-2 only
// (stdin, and its log as stdout and stderr), not the runner's sockets and
// files - before, every child held Cyclone's sockets of the runner's
// FaultListener open.

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "supervisor.hpp"

namespace mao::campaign {
namespace {

namespace fs = std::filesystem;

TEST(CampaignSupervisor, AChildInheritsOnlyDescriptorsZeroToTwo) {
  const fs::path dir = fs::temp_directory_path() / ("mao-supervisor-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Inheritable descriptors of the runner, as Cyclone's would be: a marked
  // file and a UDP socket, neither close-on-exec.
  const fs::path marker = dir / "runner-only-marker";
  const int file = ::open(marker.c_str(), O_WRONLY | O_CREAT, 0644);
  ASSERT_GE(file, 3);
  const int sock = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sock, 3);
  {
    Supervisor sut;
    // ls opens /proc/self/fd itself: one descriptor more than 0-2, named after it.
    const auto i = sut.start("lister", "lister", {"/bin/ls", "-l", "/proc/self/fd"}, dir / "ls.log", true);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (sut.child(i).running && std::chrono::steady_clock::now() < until) {
      sut.poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_FALSE(sut.child(i).running);
    EXPECT_EQ(sut.child(i).end.exit_code, 0);
  }
  ::close(file);
  ::close(sock);
  std::ifstream in(dir / "ls.log");
  std::stringstream text;
  text << in.rdbuf();
  const std::string listing = text.str();
  std::set<int> fds;
  std::string own;
  const std::regex entry(R"((\d+) -> (.*))");
  std::istringstream lines(listing);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, entry)) continue;
    const int fd = std::stoi(m[1].str());
    fds.insert(fd);
    if (fd > 2) own = m[2].str();
  }
  // 1 and 2 are the log; 0 is whatever the test's stdin is (ctest may close it).
  EXPECT_TRUE(fds.count(1) && fds.count(2)) << listing;
  const auto beyond = std::count_if(fds.begin(), fds.end(), [](int fd) { return fd > 2; });
  EXPECT_LE(beyond, 1) << "beyond 0-2 only ls's own directory:\n" << listing;
  if (beyond == 1) {
    EXPECT_NE(own.find("/proc/"), std::string::npos) << listing;
  }
  EXPECT_EQ(listing.find("runner-only-marker"), std::string::npos) << listing;
  EXPECT_EQ(listing.find("socket:"), std::string::npos) << listing;
  fs::remove_all(dir);
}

// A command run to its end (mao-site generate, hosts-netns.sh) starts as a
// supervised child does and returns its exit code and what it wrote in this
// run (the log is appended to); one still running at its timeout is killed
// with its whole process group - a script's own child too, which would
// otherwise hold the log open and outlive the runner's scenario.
TEST(CampaignSupervisor, ACommandRunToItsEndGivesItsCodeAndOutputAndIsKilledAtItsTimeout) {
  const fs::path dir = fs::temp_directory_path() / ("mao-run-to-end-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path log = dir / "commands.log";
  std::ofstream(log) << "an earlier command's line\n";
  const auto done = run_to_end({"/bin/sh", "-c", "echo out; echo err >&2; exit 3"}, log, std::chrono::seconds(10));
  EXPECT_EQ(done.exit_code, 3);
  EXPECT_EQ(done.output, "out\nerr\n") << "only this run's output";
  // A script whose child would run on: both gone at the timeout.
  const fs::path pid_file = dir / "grandchild.pid";
  const auto started = std::chrono::steady_clock::now();
  const auto late = run_to_end({"/bin/sh", "-c", "sleep 60 & echo $! > " + pid_file.string() + "; wait"}, log,
                               std::chrono::seconds(2));
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(late.exit_code, -1);
  EXPECT_LT(took_s, 30.0) << "stopped at its timeout, not at the sleep's end";
  std::ifstream pid_in(pid_file);
  pid_t grandchild = 0;
  ASSERT_TRUE(pid_in >> grandchild) << "the script wrote its child's pid";
  // Killed with the group: gone (or a zombie of init's, reaped soon).
  bool gone = false;
  for (int i = 0; i < 500 && !gone; ++i) {
    std::ifstream stat("/proc/" + std::to_string(grandchild) + "/stat");
    std::string pid, name, state;
    gone = !(stat >> pid >> name >> state) || state == "Z";
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone) << "the script's child " << grandchild << " outlived the timeout";
  if (!gone) ::kill(grandchild, SIGKILL);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::campaign
