#pragma once
// mao_fault on DDS (idl/mao.idl, README "Faults in scenario files"): the
// conversion between scenario::Fault and its message, and FaultFeed, the
// reader a service holds to learn the scenario's faults and the player's
// clock.
//
// A FaultFeed either serves a simulated part that applies the faults
// (Use::kApply: the simulated EPL source, the simulated drive), which reads
// faults() and scenario_time(), or a production path that never applies one
// (Use::kObserve: the controller, the homology model, the correlator-fed
// bridge, the COSMOS actuator). An observer logs the first fault it sees
// once ("... seen on mao_fault: not applied (production path)") and says
// `faults_seen=N, not applied` in its status detail.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "control/telescope_profile.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/events.hpp"
#include "mao.h"
#include "scenario/fault.hpp"
#include "scenario/fault_injector.hpp"

namespace mao::service {

class ServiceShell;

// The message for `fault` (its lengths in metres: the profile's unit times
// metres_per_unit) with the player's clock and the fault's state at it.
void to_message(const scenario::Fault& fault, double metres_per_unit, const std::string& telescope_id,
                double scenario_time_s, double speed, mao_msg_Fault& out);
// The fault a message describes, its lengths back in the profile's unit and
// its target checked against the profile; throws std::invalid_argument with
// the reason (an unknown kind, a radiator the profile does not have).
scenario::Fault from_message(const mao_msg_Fault& message, const control::TelescopeProfile& profile);
// The same definition (kind, target, window, parameters, seed).
bool same_definition(const scenario::Fault& a, const scenario::Fault& b) noexcept;

// The mao_fault QoS (latched state: reliable, transient-local, keep last 1 per instance).
dds_layer::QosPtr fault_qos();

class FaultFeed {
 public:
  enum class Use { kApply, kObserve };
  // `role` names the part in the log ("simulated EPL source", "controller");
  // `mine`: the faults an applier applies (the others are only listed).
  FaultFeed(ServiceShell& shell, const control::TelescopeProfile& profile, Use use, std::string role,
            scenario::FaultApplier mine = scenario::FaultApplier::kRunner);

  // kApply: called (under the service lock) when a fault was added or changed.
  void set_on_change(std::function<void()> on_change) { on_change_ = std::move(on_change); }
  // Every fault heard of, by first arrival (definitions; their states below).
  const std::vector<scenario::Fault>& faults() const noexcept { return faults_; }
  // The scenario time now by the player's clock (-inf before any sample).
  double scenario_time(std::int64_t now_ns) const noexcept { return clock_.at(now_ns); }
  // "faults_seen=N, not applied" (observer), "faults=N active=K" (applier:
  // the faults it applies, of all seen), "" when none seen.
  std::string detail() const;
  std::size_t seen() const noexcept { return faults_.size(); }

 private:
  void on_data();

  ServiceShell& shell_;
  control::TelescopeProfile profile_;
  Use use_;
  std::string role_;
  scenario::FaultApplier mine_;
  std::vector<scenario::Fault> faults_;
  std::vector<mao_msg_FaultState> states_;
  scenario::FaultClock clock_;
  std::int64_t clock_stamp_ns_ = 0;
  std::function<void()> on_change_;
  bool logged_ = false;
  std::uint64_t refused_ = 0;
  dds_layer::Topic topic_;
  dds_layer::ReaderEvents events_;
  dds_layer::Reader<mao_msg_Fault> reader_;
};

}  // namespace mao::service
