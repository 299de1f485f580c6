#pragma once
// What the node tests share: a LogSink that keeps its lines, and a scripted
// clock (test time t in s -> this host's clock and the steady clock).

#include <cmath>
#include <string>
#include <vector>

#include "node/node_types.hpp"
#include "safety/log_sink.hpp"

namespace mao::testing {

class RecordingSink final : public safety::LogSink {
 public:
  void info(const std::string& line) override { lines.push_back("info: " + line); }
  void warn(const std::string& line) override { lines.push_back("warn: " + line); }
  // Whether a line contains `part`.
  bool has(const std::string& part) const {
    for (const auto& l : lines) {
      if (l.find(part) != std::string::npos) return true;
    }
    return false;
  }
  std::vector<std::string> lines;
};

// Test time t (s) on both clocks: this host's clock starts at a whole-second
// UTC epoch, the steady clock at an arbitrary 1000 s.
constexpr std::int64_t kHostEpochNs = 1'800'000'000'000'000'000;
constexpr std::int64_t kSteadyEpochNs = 1'000'000'000'000;
inline std::int64_t host_ns(double t_s) { return kHostEpochNs + std::llround(t_s * 1e9); }
inline node::Instant at(double t_s) { return {host_ns(t_s), kSteadyEpochNs + std::llround(t_s * 1e9)}; }

}  // namespace mao::testing
