#pragma once
// The scenario player: reads the batch simulator's scenario files and
// publishes the disturbance w(t) and the elevation gamma(t) on the
// scenario's clock (t = speed x wall time since the start), at its rate.
// Faults: the scenario's [[fault]] entries are published on "mao_fault" (one
// latched instance per fault, with the player's clock: when the clock starts
// or wraps, when a fault's state changes, and once a second), so the
// simulated parts apply them at the scenario's time; elevation-jump faults
// are applied here, to the elevation published (README, "Faults in scenario
// files"). At the end (without --loop) the clock stops at the duration.

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <optional>
#include <vector>

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "scenario/scenario.hpp"
#include "service/service_shell.hpp"

namespace mao::services {

struct ScenarioPlayerSettings {
  double rate_hz = 100.0;
  double speed = 1.0;          // scenario seconds per wall-clock second
  double start_delay_s = 0.0;  // wait before t = 0 (discovery), publishing nothing
  double lead_in_s = 0.0;      // then publish the state at t = 0 this long before the clock runs
  bool loop = false;           // start again at the end, else stop the process
  bool publish_elevation = true;  // false: the elevation comes from elsewhere (COSMOS via mao-actuator)
};

// The settings checked; throws std::invalid_argument naming the option.
// Called before the service joins the DDS domain (and again by the service).
ScenarioPlayerSettings validated(ScenarioPlayerSettings settings);

class ScenarioPlayerService {
 public:
  ScenarioPlayerService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                        scenario::Scenario scenario, ScenarioPlayerSettings settings);

 private:
  void tick();
  // Publishes the faults whose state changed (all of them when `all`), with
  // the clock at scenario time t running at `speed`.
  void publish_faults(double t, double speed, std::int64_t stamp_ns, bool all);

  service::ServiceShell& shell_;
  double metres_per_unit_;
  scenario::Scenario scenario_;
  ScenarioPlayerSettings settings_;
  Eigen::VectorXd w_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point next_;
  std::uint64_t sequence_ = 0;
  dds_layer::Writer<mao_msg_Disturbance> disturbance_writer_;
  std::optional<dds_layer::Writer<mao_msg_Elevation>> elevation_writer_;
  boost::asio::steady_timer timer_;
  dds_layer::Writer<mao_msg_Fault> fault_writer_;
  std::vector<int> fault_state_;  // per fault: the state last published (-1: none)
  bool clock_running_ = false;
  std::chrono::steady_clock::time_point next_fault_refresh_;
  std::uint64_t fault_sequence_ = 0;
};

}  // namespace mao::services
