#pragma once
// The subreflector actuator service: applies the controller's commands to a
// drive backend (the simulated first-order drive, integrated in real time:
// exactly, between every tick of its own rate and every command; or COSMOS,
// cosmos_backend.hpp),
// enforcing the travel, step and slew limits itself (command_limiter.hpp), and publishes the drive state. When commands stop (application watchdog, and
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

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <vector>
#include <optional>

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/service_shell.hpp"
#include "stats/latency.hpp"
#include "services/mao_actuator/command_limiter.hpp"
#include "services/mao_actuator/drive_backend.hpp"

namespace mao::services {

struct ActuatorSettings {
  double drive_rate_hz = 250.0;      // tick rate: drive integration and the command watchdog
  double state_rate_hz = 250.0;      // state publication rate (and on every command)
  double command_deadline_s = 0.0;   // 0: 2 x the profile's sample interval
  bool publish_elevation = false;    // the drive's elevation reports on "mao_elevation"
};

// The settings with their defaults resolved against the profile; throws
// std::invalid_argument naming the option. Called before the service joins
// the DDS domain (and again by the service).
ActuatorSettings validated(ActuatorSettings settings, const control::TelescopeProfile& profile);

class ActuatorService {
 public:
  ActuatorService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                  ActuatorSettings settings, std::unique_ptr<DriveBackend> drive);
  // Logs the EPL -> applied latency over the run (see latency_).
  ~ActuatorService();

 private:
  void on_command(const mao_msg_SubreflectorCommand& c);
  void tick();
  void hold(const std::string& why);
  void publish_state(std::int64_t now);
  void on_weather(const cosmos::Weather& w);
  void refresh_input();
  std::optional<service::CommandOutcome> on_operator(const mao_msg_OperatorCommand& c);
  std::string detail() const;

  service::ServiceShell& shell_;
  control::TelescopeProfile profile_;
  ActuatorSettings settings_;
  double metres_per_unit_;
  std::unique_ptr<DriveBackend> drive_;
  CommandLimiter limiter_;
  // Each applied command's latency from its EPL sample's source time: the
  // loop's own figure, logged at shutdown.
  stats::LatencyRecorder latency_;
  Eigen::VectorXd requested_;
  // Every command passes it: fresh (its EPL time within the command deadline
  // of this host's clock), newer within one controller incarnation, from the
  // one live controller (README, "Safety").
  service::InputGate command_gate_;
  bool holding_ = true;
  std::uint64_t last_command_sequence_ = 0;
  std::uint64_t last_epl_sequence_ = 0;
  std::int64_t last_applied_ns_ = 0;
  std::chrono::steady_clock::time_point last_command_arrival_;
  std::chrono::steady_clock::time_point last_limited_;  // of the previous limiter_.apply (slew limit)
  std::chrono::steady_clock::time_point next_tick_;
  std::chrono::steady_clock::time_point last_tick_;
  int ticks_per_state_ = 1;
  int tick_count_ = 0;
  std::uint64_t state_sequence_ = 0;
  std::uint64_t weather_sequence_ = 0, elevation_sequence_ = 0;
  std::string command_trouble_;  // commands late ("" = none)
  std::string drive_trouble_;    // the drive's link ("" = none)
  std::string last_confirm_key_, last_confirm_reason_;  // the last CONFIRM_OFFSETS done (issuer#id)

  dds_layer::Reader<mao_msg_SubreflectorCommand> command_reader_;
  dds_layer::Writer<mao_msg_SubreflectorState> state_writer_;
  dds_layer::Writer<mao_msg_Weather> weather_writer_;
  std::optional<dds_layer::Writer<mao_msg_Elevation>> elevation_writer_;
  boost::asio::steady_timer timer_;
  service::FaultFeed fault_feed_;
  std::uint64_t commands_lost_ = 0;
};

}  // namespace mao::services
