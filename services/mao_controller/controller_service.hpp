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
// The controller holds while the actuator does not act: its state stale
// (actuator_state_max_age_s), or its status (mao_status of the incarnation
// whose state is followed) not ENABLED, in dry run or LOST; it then tracks
// the drive's target and resumes from it (node::ControllerNode).
// A production path: it never applies a fault (mao_fault); it reports
// faults_seen=N, not applied.
//
// The logic is node::ControllerNode (common/node/controller_node.hpp): this
// class adapts the topics to it - takes a sample, calls the node with the
// clocks, publishes what it returns, and logs and counts.

#include <Eigen/Dense>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <string>
#include <vector>

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "dds_layer/status_partition.hpp"
#include "mao.h"
#include "node/controller_node.hpp"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/node_clock.hpp"
#include "service/service_shell.hpp"
#include "stats/latency.hpp"

namespace mao::services {

// The settings and their validation are the node's (common/node).
using ControllerSettings = node::ControllerSettings;
using node::validated;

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
  // A status from peer_status_reader_: an actuator's is kept for
  // actuator_not_acting().
  void on_peer_status(const mao_msg_ComponentStatus& s);
  // Why the followed actuator does not act ("" = it acts), for the context.
  std::string actuator_not_acting() const;
  void handle(const mao_msg_EplMeasurement& epl);
  void watchdog();
  std::optional<service::CommandOutcome> on_command(const mao_msg_OperatorCommand& cmd);
  void publish(const mao_msg_EplMeasurement& epl, const node::ControllerOutput& out);
  node::ControllerContext context() const;
  std::string detail() const;

  service::ServiceShell& shell_;
  // From each EPL sample's source time to its arrival here (the first hop),
  // and to its command written (the hop and the step): with the actuator's
  // EPL -> applied figure they locate the loop's latency.
  stats::LatencyRecorder received_, commanded_;
  control::TelescopeProfile profile_;
  ControllerSettings settings_;  // validated: deadlines for the entities (the node keeps the live dry run)
  service::SpdlogSink log_sink_;
  // The per-sample logic (validity, homology age, offsets, hold, mode, the
  // gates, the watchdog's rule): this service adapts topics to it.
  node::ControllerNode node_;
  // The latest status of each actuator incarnation heard (a few: a restart
  // or a hot standby adds one; the oldest goes first).
  struct ActuatorStatus {
    std::uint64_t incarnation = 0;
    node::ActuatorStatusView view;
  };
  std::vector<ActuatorStatus> actuators_;
  static constexpr std::size_t kActuatorsKept = 4;
  std::uint64_t command_sequence_ = 0;
  std::uint64_t telemetry_sequence_ = 0;

  dds_layer::Reader<mao_msg_EplMeasurement> epl_reader_;
  dds_layer::Reader<mao_msg_HomologyCorrection> homology_reader_;
  dds_layer::Reader<mao_msg_SubreflectorState> state_reader_;
  dds_layer::Writer<mao_msg_SubreflectorCommand> command_writer_;
  dds_layer::Writer<mao_msg_ControllerTelemetry> telemetry_writer_;
  // Every service's status, this process's too: the shell's roster ignores
  // its own process, and an actuator composed beside the controller
  // (mao-services) must be heard as well.
  dds_layer::StatusReader peer_status_reader_;
  boost::asio::steady_timer watchdog_timer_;
  service::FaultFeed fault_feed_;
};

}  // namespace mao::services
