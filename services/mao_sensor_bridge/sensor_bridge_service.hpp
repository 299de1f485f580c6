#pragma once
// The EPL sensor bridge: publishes the EPL measurement (mao_epl) from one of
// two sources, and the controller cannot tell which:
// - simulated (timer-driven, --rate): y = M p + g_true(gamma) + w + noise,
//   following the actuator's state, the elevation and the scenario player's
//   disturbance;
// - correlator (push-based): one sample per completed EPL period of the VDIF
//   stream (CorrelatorEplSource). A watchdog every period notices a silent
//   stream: the bridge then publishes nothing (the controller's deadline
//   handling holds) and reports input_late with "no VDIF ..." in its status;
//   spectra refused for their time are reported the same way (vdif=refusing,
//   input_late with "VDIF time refused (N): ...");
//   the assembler / estimator counters are in the status detail and logged
//   every --counters-log-interval.
// Faults (mao_fault, README "Faults in scenario files"): the simulated
// source applies the scenario's sensor faults (scenario::EplFaultInjector on
// each sample, at the player's scenario time); the correlator source is a
// production path and never applies one (it reports faults_seen=N, not
// applied; correlator-path faults are mao-correlator-emulator's).

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <list>
#include <memory>

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "scenario/fault_injector.hpp"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/service_shell.hpp"
#include "services/mao_sensor_bridge/correlator_epl_source.hpp"
#include "services/mao_sensor_bridge/vdif_condition.hpp"
#include "services/mao_sensor_bridge/epl_source.hpp"

namespace mao::services {

enum class EplSourceKind { kSimulated, kCorrelator };

struct SensorBridgeSettings {
  EplSourceKind source = EplSourceKind::kSimulated;
  CorrelatorSourceSettings correlator;  // for kCorrelator
  double counters_log_interval_s = 10.0;  // correlator counters to the log
  double rate_hz = 0.0;  // 0: 1 / the profile's sample interval
  double noise_sigma_m = 0.0;
  std::uint64_t seed = 1;
  // Without a scenario player: w = 0 and elevation 45 deg instead of waiting
  // for mao_disturbance and mao_elevation.
  bool without_scenario = false;
};

// The settings with their defaults resolved against the profile, the
// correlator source's included; throws std::invalid_argument naming the
// option. Called before the service joins the DDS domain (and again by the
// service).
SensorBridgeSettings validated(SensorBridgeSettings settings, const control::TelescopeProfile& profile);

class SensorBridgeService {
 public:
  SensorBridgeService(service::ServiceShell& shell, const control::TelescopeProfile& profile,
                      SensorBridgeSettings settings);

 private:
  void publish();  // simulated: one sample per timer tick
  void publish_reading(const EplReading& reading, std::int64_t end_ns, double integration_s, const char* kind);
  mao_msg_EplMeasurement make_sample(const EplReading& reading, std::int64_t end_ns, double integration_s,
                                     const char* kind);
  void write_sample(const mao_msg_EplMeasurement& e);
  void publish_with_faults(std::int64_t now, double integration_s);
  void watch_vdif();  // correlator: watchdog and counters, every period
  void on_state(const mao_msg_SubreflectorState& s);
  void on_elevation(const mao_msg_Elevation& e);
  void on_disturbance(const mao_msg_Disturbance& d);
  void on_inputs();  // takes every input now (before a sample is made)
  std::string detail() const;
  std::string source_detail() const;  // the source's own part of detail()

  service::ServiceShell& shell_;
  control::TelescopeProfile profile_;
  SensorBridgeSettings settings_;
  double metres_per_unit_;
  WorldState world_;
  // The world's inputs pass the same rule as the loop's (README, "Safety").
  service::InputGate state_gate_, elevation_gate_, disturbance_gate_;
  std::unique_ptr<EplSource> source_;               // simulated
  std::unique_ptr<CorrelatorEplSource> correlator_;  // correlator
  std::string vdif_endpoint_;
  VdifState vdif_state_ = VdifState::kWaiting;  // services/mao_sensor_bridge/vdif_condition.hpp
  std::uint64_t accepted_at_check_ = 0;        // the source's accepted spectra at the previous check
  std::chrono::steady_clock::time_point started_, next_counters_log_;
  EplReading reading_;
  std::uint64_t sequence_ = 0;
  std::int64_t previous_ns_ = 0;
  std::chrono::steady_clock::time_point next_;

  dds_layer::Writer<mao_msg_EplMeasurement> epl_writer_;
  dds_layer::Reader<mao_msg_SubreflectorState> state_reader_;
  dds_layer::Reader<mao_msg_Elevation> elevation_reader_;
  dds_layer::Reader<mao_msg_Disturbance> disturbance_reader_;
  boost::asio::steady_timer timer_;
  std::uint64_t incarnation_;  // the EPL writer's: the process's, or a new one after a sequence-reset fault
  // Faults: the simulated source applies them, the correlator source only counts them.
  service::FaultFeed fault_feed_;
  scenario::EplFaultInjector fault_injector_;
  std::uint64_t fault_samples_ = 0, fault_dropped_ = 0, fault_delayed_ = 0, fault_resets_ = 0;
  std::list<boost::asio::steady_timer> delayed_;  // samples waiting for a sample-delay fault
};

}  // namespace mao::services
