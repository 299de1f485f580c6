#pragma once
// The AWPI controller's per-sample logic, free of DDS (Eigen + std): what
// mao-controller does with each EPL sample, homology correction, actuator
// state and operator command, and its watchdog. The service only adapts
// topics to it: it takes a sample, calls the node with the time, and
// publishes what the node returns (services/mao_controller).
//
// On each EPL sample (on_epl):
//   1. radiator count m of the profile, else refused;
//   2. the EPL gate (safety::ReportedGate: from the future beyond the clock
//      skew bound, older than the EPL deadline + skew, not newer within one
//      writer incarnation, a second live writer: refused, nothing changes);
//      a new writer has no interval;
//   3. y = epl_m / metres_per_unit for the valid finite radiators; an
//      invalid radiator is left out while the others determine every axis
//      (AwpiController::use_radiators), else hold; fewer valid ones than
//      min_radiators hold;
//   4. no homology correction yet, or |t_EPL - t_homology| > homology max
//      age: hold;
//   5. enabled and closed loop: the actuator must act on commands - a state
//      of it no older than actuator_state_max_age_s (default 5 T) with a
//      finite target, and its status ENABLED, not in dry run, not LOST
//      (ControllerContext::actuator_not_acting) - else hold for the actuator
//      (below); the first command after start, enable, dry run off, a new
//      actuator incarnation or a hold for the actuator starts from the
//      actuator's reported target (AwpiController::track);
//   6. offset = the operator's (SET_EPL_OFFSET) + the scheduled one at the
//      sample's source time; step with g + offset and h = the interval
//      between source times (0 after a new writer);
//   7. mode: FAULT, else STANDBY when it may not act, else HOLD (held step),
//      DRY_RUN or CLOSED_LOOP; a command only in CLOSED_LOOP.
// Hold freezes the integrator and repeats the last command; the first hold
// reason of the sample is kept (hold_reason()). A hold for the actuator
// (it does not act: its commands would change nothing) tracks the drive
// instead: each step sets the integrator so that u = the drive's last
// reported target (AwpiController::track), so nothing integrates, no
// command is sent (mode HOLD) and telemetry shows the u the drive holds,
// not a wound-up one; the loop resumes from the target then current.
// Watchdog: no sample accepted within the EPL deadline while ENABLED: hold,
// and a reason naming the silence (and the gate's last refusal).
// Outputs are in metres (the profile's unit x metres_per_unit).

#include <Eigen/Dense>
#include <optional>
#include <span>
#include <string>

#include "control/awpi_controller.hpp"
#include "control/offset_schedule.hpp"
#include "control/telescope_profile.hpp"
#include "node/node_types.hpp"
#include "safety/log_sink.hpp"
#include "safety/reported_gate.hpp"

namespace mao::node {

struct ControllerSettings {
  double epl_deadline_s = 0.0;       // EPL must arrive within this; 0: 1.5 x the profile's interval
  double homology_max_age_s = 5.0;   // |t_EPL - t_homology| bound
  bool dry_run = false;
  // Fewer valid radiators than this hold the loop; 0: n + 1 when m > n (one
  // radiator to spare, so one bad feed is not the estimate), else n.
  int min_radiators = 0;
  // The actuator's state (mao_state) the controller acts on and starts from
  // bumplessly: no older than this, s; 0: kActuatorStatePeriods x T. Bounded
  // to kActuatorStateMinPeriods .. kActuatorStateMaxPeriods x T.
  double actuator_state_max_age_s = 0.0;
  // One writer per stream: another writer of EPL, the actuator's state or the
  // homology correction takes over only once the current one is gone (its
  // process LOST or shut down: the service shell's WriterEvidence), accepted
  // by an operator, or silent this long, s; 0: kTakeoverHeartbeats of
  // heartbeat_s (the service's --heartbeat) (README, "Safety").
  double epl_takeover_s = 0.0;
  double state_takeover_s = 0.0;
  double homology_takeover_s = 0.0;
  double heartbeat_s = 0.5;
  // The scheduled EPL offsets (--epl-offset-schedule), added to the
  // operator's offset (SET_EPL_OFFSET) at each sample's source time.
  control::OffsetSchedule offset_schedule;
};

// The actuator's state may be this many loop periods T old by default
// (a state is published at 250 Hz; the loop's commands are due every T), and
// this few / many at most.
inline constexpr double kActuatorStatePeriods = 5.0;
inline constexpr double kActuatorStateMinPeriods = 2.0;
inline constexpr double kActuatorStateMaxPeriods = 100.0;

// The settings with their defaults resolved against the profile; throws
// std::invalid_argument naming the option.
ControllerSettings validated(ControllerSettings settings, const control::TelescopeProfile& profile);

// An EPL sample (mao_msg_EplMeasurement's fields the node uses; spans of at
// least radiator_count entries).
struct EplInput : SampleId {
  int radiator_count = 0;
  std::span<const double> epl_m;
  std::span<const bool> valid;
};

// A homology correction (mao_msg_HomologyCorrection).
struct HomologyInput : SampleId {
  int radiator_count = 0;
  std::span<const double> g_m;
};

// The actuator's state (mao_msg_SubreflectorState).
struct ActuatorStateInput : SampleId {
  int axis_count = 0;
  std::span<const double> target_m;
};

enum class ControllerMode { kStandby, kClosedLoop, kHold, kDryRun, kFault };

// What on_epl gives back: whether the sample passed the gate, whether it was
// refused (counted as rejected), and, when stepped, what to publish.
struct ControllerOutput {
  bool accepted = false;   // passed the gate (a late input is over)
  bool refused = false;    // refused: nothing to publish
  bool publish = false;    // telemetry to publish (and a command in kClosedLoop)
  ControllerMode mode = ControllerMode::kStandby;
  double interval_s = 0.0;
  const control::AwpiStepResult* step = nullptr;  // the core's result (profile unit)
  // In metres: m entries ...
  Eigen::VectorXd q_hat_m, g_m, epl_offset_m;
  // ... n entries; saturation: +1 upper, -1 lower, 0 none.
  Eigen::VectorXd xi_hat_m, v_m_times_s, u_tilde_m, u_m;
  Eigen::VectorXi saturation;
};

// What the controller's shell knows of the actuator it follows (the one
// whose mao_state it takes) from that instance's mao_status and the roster.
struct ActuatorStatusView {
  bool heard = false;    // a status of this actuator incarnation arrived
  bool lost = false;     // LOST by the roster's rule
  bool enabled = false;  // its lifecycle is ENABLED
  std::string state;     // its lifecycle as published ("STANDBY", "FAULT", ...)
  std::string reason;    // its status reason
  bool dry_run = false;  // dry_run=1 in its detail (COSMOS: limits applied, nothing sent)
};
// Why that actuator does not act on commands ("" = it acts): no status yet
// (it is still listening), LOST, not ENABLED, dry run.
std::string actuator_not_acting(const ActuatorStatusView& actuator);

// The caller's view of itself on each sample.
struct ControllerContext {
  Instant now;
  bool may_act = false;  // ENABLED and no other live instance (ServiceShell::may_act)
  bool fault = false;    // lifecycle FAULT
  // Why the actuator does not act on commands (actuator_not_acting); "" = it
  // acts, or nothing is known beyond its state.
  std::string actuator_not_acting;
};

class ControllerNode {
 public:
  // settings are validated (throws std::invalid_argument naming the option);
  // enabled: ENABLED at start (else the core holds).
  ControllerNode(control::TelescopeProfile profile, ControllerSettings settings, double max_clock_skew_s,
                 double metres_per_unit, bool enabled, Instant now, safety::LogSink& log);
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  const ControllerOutput& on_epl(const EplInput& epl, const ControllerContext& ctx);
  // false: refused (counted as rejected by the caller).
  bool on_homology(const HomologyInput& h, Instant now);
  void on_actuator_state(const ActuatorStateInput& s, Instant now);

  // The lifecycle changed: ENABLED releases (the next command starts from the
  // actuator's target, the deadline counts from now), anything else holds.
  void set_enabled(bool enabled, Instant now);
  // Cyclone's requested-deadline-missed on the EPL reader.
  void deadline_missed();
  // What the service shell knows about writers (safety::SampleGate), for
  // every input gate.
  void set_writer_evidence(const safety::WriterEvidence* evidence) noexcept {
    for (auto* gate : {&epl_gate_, &homology_gate_, &state_gate_}) gate->set_evidence(evidence);
  }

  // The watchdog at `now`: the reason when it fires (ENABLED, not already
  // late, no sample accepted within the EPL deadline; the core then holds),
  // and when to look again (steady ns): the running deadline's expiry
  // + 0.1 ms while watching, else deadline / 3 capped at 50 ms.
  struct Watch {
    std::optional<std::string> late;
    std::int64_t next_steady_ns = 0;
  };
  Watch watchdog(Instant now, bool enabled, bool input_late);

  // Operator commands (values as sent, metres where lengths). enabled: the
  // lifecycle is ENABLED.
  Reply set_gains(std::span<const double> values);
  Reply set_epl_offset(std::span<const double> values);
  Reply set_dry_run(std::span<const double> values);
  Reply reset(bool enabled);

  // key=value text for the status detail (mode, hold reason, radiators used,
  // gains, the gates' refusals, a second EPL writer or actuator seen within 1 s).
  std::string detail(std::int64_t now_host_ns) const;
  const std::string& hold_reason() const noexcept { return hold_reason_; }
  // Holding because the actuator does not act (tracking its target).
  bool held_for_actuator() const noexcept { return held_for_actuator_; }
  // The incarnation of the actuator whose state is followed (0: none yet).
  std::uint64_t actuator_incarnation() const noexcept {
    return state_gate_.gate().have_writer() ? state_gate_.gate().writer() : 0;
  }
  bool dry_run() const noexcept { return settings_.dry_run; }
  const ControllerSettings& settings() const noexcept { return settings_; }
  const control::AwpiController& core() const noexcept { return core_; }
  const control::TelescopeProfile& profile() const noexcept { return profile_; }

 private:
  void align_to_actuator();
  // Why the actuator does not act now ("" = it acts): its state missing,
  // stale or without a target, or ctx.actuator_not_acting.
  std::string actuator_trouble(const ControllerContext& ctx) const;
  std::string invalid_radiators() const;
  void hold_for(const std::string& why);
  void fill(const control::AwpiStepResult& r);

  control::TelescopeProfile profile_;
  ControllerSettings settings_;
  double metres_per_unit_;
  safety::LogSink& log_;
  control::AwpiController core_;
  Eigen::VectorXd y_;                              // profile units
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used_;    // radiators valid in this sample
  Eigen::VectorXd g_, g_plus_offset_, epl_offset_;  // profile units; epl_offset_: the operator's
  Eigen::VectorXd offset_in_effect_;                // operator's + scheduled, this sample
  std::int64_t homology_time_ns_ = 0;
  bool have_homology_ = false;
  std::int64_t previous_epl_time_ns_ = 0;
  std::int64_t last_epl_arrival_ns_ = 0;  // steady
  std::string hold_reason_;
  Eigen::Index min_radiators_;
  safety::ReportedGate epl_gate_, homology_gate_, state_gate_;
  // The actuator as last reported (mao_state): its target, profile units.
  Eigen::VectorXd actuator_target_;
  std::int64_t actuator_state_ns_ = 0;   // this host's clock when it arrived (0: never)
  bool actuator_target_known_ = false;   // its target was finite
  bool align_pending_ = true;            // the next command starts from actuator_target_
  bool held_for_actuator_ = false;       // this sample holds because the actuator does not act
  std::uint64_t refused_at_last_accept_ = 0;  // epl_gate_'s refusals when the last sample was accepted
  ControllerOutput out_;
};

}  // namespace mao::node
