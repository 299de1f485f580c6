#pragma once
// What the nodes (controller_node.hpp, actuator_node.hpp) take and give
// besides their samples: the time, injected by the caller, and an operator
// command's reply. Standard library only.

#include <cstdint>
#include <string>

namespace mao::node {

// "Now" as the caller's clocks tell it. host_ns: this host's clock (ns since
// the epoch), what sample times are judged against (freshness, ages of
// states); steady_ns: a monotonic clock, for deadlines and the drive's
// elapsed time (a step of the host clock does not fire or stretch them).
// A service passes the real clocks; a test or a simulator its own.
struct Instant {
  std::int64_t host_ns = 0;
  std::int64_t steady_ns = 0;
};

inline double seconds_between(std::int64_t later_ns, std::int64_t earlier_ns) noexcept {
  return static_cast<double>(later_ns - earlier_ns) * 1e-9;
}

// The answer to an operator command: done (what was done) or refused (why).
struct Reply {
  bool ok = true;
  std::string reason;
  bool changed = false;  // the node's state changed: the caller publishes its status
};

// The identity every mao sample carries (README, "Safety"), as the input
// gates judge it.
struct SampleId {
  std::uint64_t writer_incarnation = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
};

// Throws std::invalid_argument "<option> <value>: must be > 0" unless value
// is finite and > 0.
void require_positive(double value, const char* option);

// A stream's take-over time by default: this many heartbeats of the
// service, the roster's LOST rule (service/roster.hpp: kLostAfterHeartbeats).
inline constexpr double kTakeoverHeartbeats = 3.0;
// `takeover_s` resolved: 0 -> kTakeoverHeartbeats x heartbeat_s; then
// require_positive(option).
double resolved_takeover(double takeover_s, double heartbeat_s, const char* option);
// `settings` with the service's heartbeat (take-over times left 0 default
// to kTakeoverHeartbeats of it when validated).
template <class Settings>
Settings with_heartbeat(Settings settings, double heartbeat_s) {
  settings.heartbeat_s = heartbeat_s;
  return settings;
}

}  // namespace mao::node
