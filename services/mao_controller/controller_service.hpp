#pragma once
// The AWPI controller service: on each EPL sample it runs the core
// AwpiController::step with the sample's own interval, using the homology
// correction for that elevation (never one older than a bound) and the
// operator's EPL offset, and publishes the subreflector command and the
// telemetry.
//
// Late data is handled, not only logged: when EPL samples stop (application
// watchdog, and Cyclone's requested-deadline-missed) or the homology
// correction is stale, the integrator freezes and the last command is held;
// the loop resumes on the next good sample without integrating the gap.
// Modes: STANDBY (telemetry only), ENABLED closed loop, ENABLED dry run
// (telemetry only, no command), FAULT.
//
// Safety (README, "Safety"): every EPL sample, homology correction and
// actuator state passes an InputGate (freshness against this host's clock,
// order within one writer incarnation, one writer per stream); the first
// command after start, enable, dry run off or a new actuator starts from the
// actuator's reported target (AwpiController::track), so a restarted
// controller does not jump; fewer valid radiators than min_radiators hold.
// A production path: it never applies a fault (mao_fault); it reports
// faults_seen=N, not applied.

#include <Eigen/Dense>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <string>

#include "control/awpi_controller.hpp"
#include "control/offset_schedule.hpp"
#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/service_shell.hpp"
#include "stats/latency.hpp"

namespace mao::services {

struct ControllerSettings {
  double epl_deadline_s = 0.0;       // EPL must arrive within this; 0: 1.5 x the profile's interval
  double homology_max_age_s = 5.0;   // |t_EPL - t_homology| bound
  bool dry_run = false;
  // Fewer valid radiators than this hold the loop; 0: n + 1 when m > n (one
  // radiator to spare, so one bad feed is not the estimate), else n.
  int min_radiators = 0;
  // The actuator's state (mao_state) the controller starts from bumplessly:
  // no older than this, s.
  double actuator_state_max_age_s = 1.0;
  // The scheduled EPL offsets (--epl-offset-schedule), added to the
  // operator's offset (SET_EPL_OFFSET) at each sample's source time.
  control::OffsetSchedule offset_schedule;
};

// The settings with their defaults resolved against the profile; throws
// std::invalid_argument naming the option. Called before the service joins
// the DDS domain (and again by the service).
ControllerSettings validated(ControllerSettings settings, const control::TelescopeProfile& profile);

class ControllerService {
 public:
  ControllerService(service::ServiceShell& shell, control::TelescopeProfile profile,
                    ControllerSettings settings);
  // Logs the per-hop latencies measured over the run (received_, commanded_).
  ~ControllerService();
  ControllerService(const ControllerService&) = delete;
  ControllerService& operator=(const ControllerService&) = delete;

 private:
  void on_homology(const mao_msg_HomologyCorrection& h);
  void on_state(const mao_msg_SubreflectorState& st);
  // Whether the first command can start from the actuator's target now;
  // holds with the reason if not.
  bool align_to_actuator();
  std::string invalid_radiators() const;  // names of the radiators not used, "a,b"
  void handle(const mao_msg_EplMeasurement& epl);
  void watchdog();
  void hold_for(const std::string& why);
  std::optional<service::CommandOutcome> on_command(const mao_msg_OperatorCommand& cmd);
  void publish(const mao_msg_EplMeasurement& epl, const control::AwpiStepResult& r, mao_msg_ControllerMode mode);
  std::string detail() const;

  service::ServiceShell& shell_;
  // From each EPL sample's source time to its arrival here (the first hop),
  // and to its command written (the hop and the step): with the actuator's
  // EPL -> applied figure they locate the loop's latency.
  stats::LatencyRecorder received_, commanded_;
  control::TelescopeProfile profile_;
  ControllerSettings settings_;
  double metres_per_unit_;
  control::AwpiController core_;
  Eigen::VectorXd y_;                              // profile units
  Eigen::Matrix<bool, Eigen::Dynamic, 1> used_;    // radiators valid in this sample
  Eigen::VectorXd g_, g_plus_offset_, epl_offset_;  // profile units; epl_offset_: the operator's
  Eigen::VectorXd offset_in_effect_;                // operator's + scheduled, this sample
  std::int64_t homology_time_ns_ = 0;
  bool have_homology_ = false;
  std::int64_t previous_epl_time_ns_ = 0;
  std::chrono::steady_clock::time_point last_epl_arrival_;
  bool seen_epl_ = false;
  std::string hold_reason_;
  std::uint64_t command_sequence_ = 0;
  std::uint64_t telemetry_sequence_ = 0;
  Eigen::Index min_radiators_;
  service::InputGate epl_gate_, homology_gate_, state_gate_;
  // The actuator as last reported (mao_state): its target, profile units.
  Eigen::VectorXd actuator_target_;
  std::int64_t actuator_state_ns_ = 0;   // this host's clock when it arrived (0: never)
  bool actuator_target_known_ = false;   // its target was finite
  bool align_pending_ = true;            // the next command starts from actuator_target_
  std::uint64_t refused_at_last_accept_ = 0;  // epl_gate_'s refusals when the last sample was accepted

  dds_layer::Reader<mao_msg_EplMeasurement> epl_reader_;
  dds_layer::Reader<mao_msg_HomologyCorrection> homology_reader_;
  dds_layer::Reader<mao_msg_SubreflectorState> state_reader_;
  dds_layer::Writer<mao_msg_SubreflectorCommand> command_writer_;
  dds_layer::Writer<mao_msg_ControllerTelemetry> telemetry_writer_;
  boost::asio::steady_timer watchdog_timer_;
  service::FaultFeed fault_feed_;
};

}  // namespace mao::services
