#pragma once
// The subreflector actuator's logic, free of DDS (Eigen + std): what
// mao-actuator does with each command, on each tick of its drive rate and on
// an operator's CONFIRM_OFFSETS / SET_DRY_RUN, over a DriveBackend (the
// simulated drive or COSMOS). The service only adapts topics to it: it takes
// a command, calls the node with the time, and publishes the state the node
// gives (services/mao_actuator).
//
// A command (on_command) is used when
//   1. it has the profile's n axes and finite values, else refused;
//   2. it passes the command gate (safety::ReportedGate: from the future
//      beyond the clock skew bound, older than the command deadline + skew,
//      not newer within one controller incarnation, a second live
//      controller: refused);
//   3. the caller may act (ENABLED, the one live instance), else ignored;
//   4. the drive does not lose it (a simulated commands-lost fault: it
//      counts as arrived, the drive keeps the previous target).
// Then the drive is advanced to now on the old target, a hold ends (the
// limiter re-based on the drive's hold point: no jump) and the target is
// CommandLimiter::apply(u / metres_per_unit, time since the previous apply):
// travel, per-command step and slew limits.
// tick(): advances the drive; no command within the command deadline holds
// (the limiter and target re-based on the drive's hold point); the drive's
// own trouble is reported; every ticks_per_state-th tick publishes the state.
// The input trouble (the drive's first, else commands late; "" = none) goes
// to the report callback whenever it is re-judged, as the service's
// input_late.

#include <Eigen/Dense>
#include <functional>
#include <span>
#include <string>

#include "control/telescope_profile.hpp"
#include "node/command_limiter.hpp"
#include "node/drive_backend.hpp"
#include "node/node_types.hpp"
#include "node/stall_monitor.hpp"
#include "safety/log_sink.hpp"
#include "safety/reported_gate.hpp"

namespace mao::node {

struct ActuatorSettings {
  double drive_rate_hz = 250.0;      // tick rate: drive integration and the command watchdog
  double state_rate_hz = 250.0;      // state publication rate (and on every command)
  double command_deadline_s = 0.0;   // 0: 2 x the profile's sample interval
  bool publish_elevation = false;    // the drive's elevation reports on "mao_elevation"
  // Another controller's commands are followed only once the current one is
  // gone (LOST or shut down), accepted by an operator, or silent this long,
  // s; 0: kTakeoverHeartbeats of heartbeat_s (README, "Safety").
  double command_takeover_s = 0.0;
  double heartbeat_s = 0.5;  // the service's --heartbeat
};

// The settings with their defaults resolved against the profile; throws
// std::invalid_argument naming the option.
ActuatorSettings validated(ActuatorSettings settings, const control::TelescopeProfile& profile);

// A subreflector command (mao_msg_SubreflectorCommand's fields the node uses;
// u_m has at least axis_count entries).
struct CommandInput : SampleId {
  std::uint64_t epl_sequence = 0;
  int axis_count = 0;
  std::span<const double> u_m;
};

enum class CommandVerdict {
  kRefusedShape,  // wrong axis count or a value not finite (counted as rejected)
  kRefusedGate,   // refused by the command gate (counted as rejected)
  kIgnored,       // may not act
  kLost,          // the drive lost it (commands-lost): counts as arrived
  kApplied,       // the drive follows its limited target; publish the state
};

// The drive state to publish, metres.
struct ActuatorState {
  std::uint64_t command_sequence = 0;  // last applied (0: none)
  std::uint64_t epl_sequence = 0;
  std::int64_t command_applied_time_ns = 0;
  Eigen::VectorXd p_m, target_m;
  bool holding = true;
};

class ActuatorNode {
 public:
  using InputReport = std::function<void(const std::string& why)>;
  // settings are validated (throws std::invalid_argument naming the option).
  // The drive is the caller's and outlives the node. report: the input
  // trouble re-judged ("" = none).
  ActuatorNode(const control::TelescopeProfile& profile, ActuatorSettings settings, double max_clock_skew_s,
               double metres_per_unit, DriveBackend& drive, Instant now, safety::LogSink& log, InputReport report);
  ActuatorNode(const ActuatorNode&) = delete;
  ActuatorNode& operator=(const ActuatorNode&) = delete;

  CommandVerdict on_command(const CommandInput& c, Instant now, bool may_act);
  // One tick at the drive rate; true: publish the state now.
  bool tick(Instant now, bool enabled);
  // Hold the drive's hold point; enabled: report `why` as the input trouble.
  void hold(const std::string& why, bool enabled);
  // The lifecycle changed: anything but ENABLED holds; the deadline counts from now.
  void set_enabled(bool enabled, Instant now);

  // CONFIRM_OFFSETS from `issuer_key` ("issuer#id": a re-sent one is done
  // once and answered as the first time). values: the offsets in m per axis
  // in profile order, then optionally a force flag (1; 0 or absent: not
  // forced). Refused (naming the axis) when not finite or beyond travel, and,
  // unless forced, when an axis differs from the offsets the drive holds by
  // its own record (DriveBackend::target(), when known) by more than
  // step_max. Done: the reason names what the drive took per axis in mm and
  // m. Reply::changed: the status should be published.
  Reply confirm_offsets(const std::string& issuer_key, std::span<const double> values);
  Reply set_dry_run(std::span<const double> values);

  // The state now into `out` (its vectors keep their storage).
  void state(ActuatorState& out) const;
  // key=value text for the status detail: the axes by name and their step_max
  // (node/axis_names.hpp), the drive's link, the limits' counts, the gate's
  // refusals, a second controller.
  std::string detail(std::int64_t now_host_ns) const;
  bool holding() const noexcept { return holding_; }
  std::uint64_t commands_lost() const noexcept { return commands_lost_; }
  const LimitCounts& limit_counts() const noexcept { return limiter_.counts(); }
  const ActuatorSettings& settings() const noexcept { return settings_; }
  // What the service shell knows about writers (safety::SampleGate).
  void set_writer_evidence(const safety::WriterEvidence* evidence) noexcept { command_gate_.set_evidence(evidence); }

 private:
  void refresh_input();

  control::TelescopeProfile profile_;
  ActuatorSettings settings_;
  double metres_per_unit_;
  DriveBackend& drive_;
  safety::LogSink& log_;
  InputReport report_;
  CommandLimiter limiter_;
  Eigen::VectorXd requested_;
  // Every command passes it: fresh (its EPL time within the command deadline
  // of this host's clock), newer within one controller incarnation, from the
  // one live controller (README, "Safety").
  safety::ReportedGate command_gate_;
  bool holding_ = true;
  std::uint64_t last_command_sequence_ = 0;
  std::uint64_t last_epl_sequence_ = 0;
  std::int64_t last_applied_ns_ = 0;
  std::int64_t last_command_arrival_ns_ = 0;  // steady
  std::int64_t last_limited_ns_ = 0;          // steady, of the previous limiter_.apply (slew limit)
  std::int64_t last_tick_ns_ = 0;             // steady
  int ticks_per_state_ = 1;
  int tick_count_ = 0;
  std::string command_trouble_;  // commands late ("" = none)
  std::string drive_trouble_;    // the drive's link ("" = none)
  std::string last_confirm_key_, last_confirm_reason_;  // the last CONFIRM_OFFSETS done (issuer#id)
  std::uint64_t commands_lost_ = 0;
  StallMonitor stall_{profile_.time_constant_s};  // an axis not following: shown as the drive's trouble
};

}  // namespace mao::node
