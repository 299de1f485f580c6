#pragma once
// mao_fault on DDS (idl/mao.idl, README "Faults in scenario files"): the
// conversion between scenario::Fault and its message, and FaultBook, what a
// receiver knows of the scenario's faults and the player's clock. Used by
// the services' FaultFeed (fault_feed.hpp) and by the emulators, which poll
// a reader of their own.

#include <cstdint>
#include <string>
#include <vector>

#include "dds_layer/qos.hpp"
#include "mao.h"
#include "scenario/fault.hpp"
#include "scenario/fault_injector.hpp"

namespace mao::service {

// What a receiver checks a fault's target against, and its length unit.
struct FaultContext {
  std::vector<std::string> radiator_names, axis_names;
  double metres_per_unit = 1.0;
};

// The message for `fault` (its lengths in metres: the profile's unit times
// metres_per_unit) with the player's clock and the fault's state at it. The
// clock is one reading: scenario_time_s is the scenario time at the wall-clock
// instant stamp_ns (a receiver anchors its FaultClock on the pair, so a stamp
// taken later than the time would shift every fault it times).
void to_message(const scenario::Fault& fault, double metres_per_unit, const std::string& telescope_id,
                double scenario_time_s, double speed, std::int64_t stamp_ns, mao_msg_Fault& out);
// The fault a message describes, its lengths back in the receiver's unit and
// its target checked against the receiver's names; throws
// std::invalid_argument with the reason (an unknown kind, a radiator the
// profile does not have).
scenario::Fault from_message(const mao_msg_Fault& message, const FaultContext& context);
// The same definition (kind, target, window, parameters, seed).
bool same_definition(const scenario::Fault& a, const scenario::Fault& b) noexcept;

// The mao_fault QoS (latched state: reliable, transient-local, keep last 1 per instance).
dds_layer::QosPtr fault_qos();

// Every fault heard of (by first arrival), its latest state, and the
// player's clock from the newest sample.
class FaultBook {
 public:
  enum class Heard { kNew, kChanged, kStateChanged, kSame, kRefused };
  explicit FaultBook(FaultContext context) : context_(std::move(context)) {}

  // One mao_fault sample (of this telescope). `why` gets the reason of a refusal.
  Heard accept(const mao_msg_Fault& message, std::string* why = nullptr);

  const std::vector<scenario::Fault>& faults() const noexcept { return faults_; }
  const std::vector<mao_msg_FaultState>& states() const noexcept { return states_; }
  // The scenario time now by the player's clock (-inf before any sample).
  double scenario_time(std::int64_t now_ns) const noexcept { return clock_.at(now_ns); }
  std::uint64_t refused() const noexcept { return refused_; }

 private:
  FaultContext context_;
  std::vector<scenario::Fault> faults_;
  std::vector<mao_msg_FaultState> states_;
  scenario::FaultClock clock_;
  std::int64_t clock_stamp_ns_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace mao::service
