#pragma once
// The subreflector actuator service: applies the controller's commands to a
// drive backend (the simulated first-order drive, integrated in real time:
// exactly, between every tick of its own rate and every command; or COSMOS,
// cosmos_backend.hpp),
// enforcing the travel, step and slew limits itself (node/command_limiter.hpp), and publishes the drive state. When commands stop (application watchdog, and
// Cyclone's requested-deadline-missed) or the service is not ENABLED, it
// holds the current position and says so in its state and status.
//
// State published: target_m = the target the drive follows (COSMOS: the
// offsets COSMOS confirmed), p_m = the drive position (modelled for both
// backends: COSMOS gives no read-back). A drive whose link is in trouble
// (COSMOS down, timing out, answering garbage) makes the service report
// input trouble (input_late, with the drive's reason) until it recovers.
// Weather and elevation the drive reports (COSMOS pullwte) are published on
// "mao_weather" and, if publish_elevation, on "mao_elevation".
// Faults (mao_fault): the simulated drive applies the scenario's drive
// faults (DriveBackend::set_faults); COSMOS is a production path and never
// does (the status says faults_seen=N, not applied). A command the drive
// loses (commands-lost) was received: it counts as arrived, so the actuator
// does not hold, and the drive keeps following the previous one.
//
// The logic is node::ActuatorNode (common/node/actuator_node.hpp) over the
// DriveBackend this service owns: this class adapts the topics to it.

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <vector>
#include <optional>

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "node/actuator_node.hpp"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/node_clock.hpp"
#include "service/service_shell.hpp"
#include "stats/latency.hpp"

namespace mao::services {

// The settings and their validation are the node's (common/node).
using ActuatorSettings = node::ActuatorSettings;
using node::validated;
using node::DriveBackend;
using node::SimulatedDrive;

class ActuatorService {
 public:
  ActuatorService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                  ActuatorSettings settings, std::unique_ptr<DriveBackend> drive);
  // Logs the EPL -> applied latency over the run (see latency_).
  ~ActuatorService();

 private:
  void on_command(const mao_msg_SubreflectorCommand& c);
  void tick();
  void publish_state(std::int64_t now);
  void on_weather(const cosmos::Weather& w);
  std::optional<service::CommandOutcome> on_operator(const mao_msg_OperatorCommand& c);
  std::string detail() const;
  bool enabled() const { return shell_.lifecycle().state() == service::State::kEnabled; }

  service::ServiceShell& shell_;
  control::TelescopeProfile profile_;
  ActuatorSettings settings_;  // validated: deadlines and rates for the entities and the tick
  std::unique_ptr<DriveBackend> drive_;
  // Each applied command's latency from its EPL sample's source time: the
  // loop's own figure, logged at shutdown.
  stats::LatencyRecorder latency_;
  service::SpdlogSink log_sink_;
  // The logic (command checks, the gate, limits, hold, the watchdog's rule):
  // this service adapts topics to it.
  node::ActuatorNode node_;
  node::ActuatorState state_;  // the last state published (its storage reused)
  std::chrono::steady_clock::time_point next_tick_;
  std::uint64_t state_sequence_ = 0;
  std::uint64_t weather_sequence_ = 0, elevation_sequence_ = 0;

  dds_layer::Reader<mao_msg_SubreflectorCommand> command_reader_;
  dds_layer::Writer<mao_msg_SubreflectorState> state_writer_;
  dds_layer::Writer<mao_msg_Weather> weather_writer_;
  std::optional<dds_layer::Writer<mao_msg_Elevation>> elevation_writer_;
  boost::asio::steady_timer timer_;
  service::FaultFeed fault_feed_;
};

}  // namespace mao::services
