#pragma once
// mao-cosmos-emulator as a child process for the tests: started on a port (0:
// a free one, read back from its "listening 127.0.0.1:<port>" line), its log
// read line by line, and its control lines ("emu ...") sent on a connection
// of their own.

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "service_process.hpp"

namespace mao::testing {

inline std::vector<std::string> read_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

struct CosmosEmulatorProcess {
  // Runs at most lifetime_s (its --lifetime; timeout -s KILL 10 s later).
  // Throws if it prints no port within 10 s.
  explicit CosmosEmulatorProcess(std::filesystem::path log_file, std::vector<std::string> args = {},
                                 std::uint16_t at = 0, int lifetime_s = 90)
      : log(std::move(log_file)) {
    std::vector<std::string> a{"--port", std::to_string(at), "--lifetime", std::to_string(lifetime_s)};
    a.insert(a.end(), args.begin(), args.end());
    process = std::make_unique<ServiceProcess>("mao-cosmos-emulator", a, log, lifetime_s + 10);
    const std::regex listening(R"(^listening 127\.0\.0\.1:(\d+)$)");
    for (const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
         std::chrono::steady_clock::now() < end && port == 0;) {
      const auto lines = read_lines(log);
      std::smatch m;
      if (!lines.empty() && std::regex_match(lines.front(), m, listening)) {
        port = static_cast<std::uint16_t>(std::stoi(m[1]));
      }
      if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (port == 0) throw std::runtime_error("the COSMOS emulator did not print its port; see " + log.string());
  }

  // The lines the emulator received (the text inside recv <conn> "...").
  std::vector<std::string> received() const {
    std::vector<std::string> r;
    const std::regex recv(R"re(^recv \d+ "(.*)"$)re");
    for (const auto& l : read_lines(log)) {
      std::smatch m;
      if (std::regex_match(l, m, recv)) r.push_back(m[1]);
    }
    return r;
  }
  std::vector<std::string> received_pushsub() const {
    std::vector<std::string> r;
    for (const auto& l : received()) {
      if (l.rfind("pushsub", 0) == 0) r.push_back(l);
    }
    return r;
  }
  bool log_contains(const std::string& s) const {
    for (const auto& l : read_lines(log)) {
      if (l.find(s) != std::string::npos) return true;
    }
    return false;
  }
  // One emulator-control line on its own connection (2 s receive timeout); the reply line.
  std::string control(const std::string& line) const {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{2, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    std::string reply;
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
      const std::string out = line + "\n";
      if (::send(fd, out.data(), out.size(), 0) == static_cast<ssize_t>(out.size())) {
        char c = 0;
        while (::recv(fd, &c, 1, 0) == 1 && c != '\n') reply += c;
      }
    }
    ::close(fd);
    return reply;
  }

  std::filesystem::path log;
  std::unique_ptr<ServiceProcess> process;
  std::uint16_t port = 0;
};

}  // namespace mao::testing
