#pragma once
// FaultFeed: the mao_fault reader a service holds (fault_message.hpp), to
// learn the scenario's faults and the player's clock.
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
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "service/fault_message.hpp"

namespace mao::service {

class ServiceShell;

// The names and unit a profile checks faults against.
FaultContext fault_context(const control::TelescopeProfile& profile);

class FaultFeed {
 public:
  enum class Use { kApply, kObserve };
  // `role` names the part in the log ("simulated EPL source", "controller");
  // `mine`: the faults an applier applies (the others are only listed).
  FaultFeed(ServiceShell& shell, const control::TelescopeProfile& profile, Use use, std::string role,
            scenario::FaultApplier mine = scenario::FaultApplier::kRunner);

  // kApply: called (under the service lock) when a fault was added or changed.
  void set_on_change(std::function<void()> on_change) { on_change_ = std::move(on_change); }
  // Every fault heard of, by first arrival (definitions; their states in the book).
  const std::vector<scenario::Fault>& faults() const noexcept { return book_.faults(); }
  // The scenario time now by the player's clock (-inf before any sample).
  double scenario_time(std::int64_t now_ns) const noexcept { return book_.scenario_time(now_ns); }
  // "faults_seen=N, not applied" (observer), "faults=K/N active=A" (applier:
  // the K faults it applies of N seen, A of them active), "" when none seen.
  std::string detail() const;
  std::size_t seen() const noexcept { return book_.faults().size(); }

 private:
  void on_fault(const mao_msg_Fault& m);

  ServiceShell& shell_;
  Use use_;
  std::string role_;
  scenario::FaultApplier mine_;
  FaultBook book_;
  std::function<void()> on_change_;
  bool logged_ = false;
  bool changed_ = false;  // a fault added or changed in this take
  dds_layer::Reader<mao_msg_Fault> reader_;
};

}  // namespace mao::service
