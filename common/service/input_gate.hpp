#pragma once
// A service's input gate: safety::ReportedGate (the pure rule and its
// reporting: freshness against this host's clock, order within one writer
// incarnation, one writer per stream) writing to the service's logger.
// Every periodic sample and command a mao service uses passes one of these
// (README, "Safety").

#include <spdlog/spdlog.h>

#include <string>

#include "safety/reported_gate.hpp"
#include "service/roster.hpp"

namespace mao::service {

// Limits for a stream a service follows without a deadline of its own
// (elevation, disturbance, the drive's state): refused beyond the clock skew
// bound ahead or max_age_s behind this host's clock; another writer takes
// over only once the current one is gone (the shell's WriterEvidence: set it
// with set_evidence), accepted by an operator, or silent for
// kLostAfterHeartbeats of the service's heartbeat_s.
inline safety::GateLimits follow_limits(double max_clock_skew_s, double max_age_s, double heartbeat_s) {
  return {.max_future_s = max_clock_skew_s, .max_age_s = max_age_s, .takeover_s = kLostAfterHeartbeats * heartbeat_s};
}

// A LogSink on an spdlog logger (for the pure gates and nodes).
class SpdlogSink final : public safety::LogSink {
 public:
  explicit SpdlogSink(spdlog::logger& log) : log_(log) {}
  void info(const std::string& line) override;
  void warn(const std::string& line) override;

 private:
  spdlog::logger& log_;
};

// The sink an InputGate owns (a base, so that it exists before the gate).
struct OwnedSpdlogSink {
  explicit OwnedSpdlogSink(spdlog::logger& log) : sink_(log) {}
  SpdlogSink sink_;
};

class InputGate : private OwnedSpdlogSink, public safety::ReportedGate {
 public:
  InputGate(std::string what, std::string key, safety::GateLimits limits, spdlog::logger& log)
      : OwnedSpdlogSink(log), ReportedGate(std::move(what), std::move(key), limits, sink_) {}
  InputGate(const InputGate&) = delete;
  InputGate& operator=(const InputGate&) = delete;
};

}  // namespace mao::service
