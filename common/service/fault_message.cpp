#include "service/fault_message.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "dds_layer/clock.hpp"
#include "dds_layer/fixed_text.hpp"

namespace mao::service {

using dds_layer::copy_name;

namespace {

template <std::size_t N>
std::string text_of(const char (&s)[N]) {
  return std::string(s, strnlen(s, N));
}

constexpr std::size_t kWireParams = 8;  // mao_msg_Fault::parameters
static_assert(scenario::kParamCount <= kWireParams, "mao_fault carries every parameter slot");

mao_msg_FaultState wire_state(scenario::FaultState s) {
  switch (s) {
    case scenario::FaultState::kPending: return mao_msg_FAULT_PENDING;
    case scenario::FaultState::kActive: return mao_msg_FAULT_ACTIVE;
    case scenario::FaultState::kCleared: return mao_msg_FAULT_CLEARED;
  }
  return mao_msg_FAULT_PENDING;
}

// Metres per profile unit for the length slots of the kind, 1 elsewhere.
double slot_scale(const scenario::Fault& f, std::size_t slot, double metres_per_unit) {
  for (const auto& p : scenario::kind_spec(f.kind).params) {
    if (static_cast<std::size_t>(p.slot) == slot && p.length) return metres_per_unit;
  }
  return 1.0;
}

}  // namespace

void to_message(const scenario::Fault& fault, double metres_per_unit, const std::string& telescope_id,
                double scenario_time_s, double speed, std::int64_t stamp_ns, mao_msg_Fault& out) {
  out = mao_msg_Fault{};
  copy_name(out.telescope_id, telescope_id);
  copy_name(out.fault_id, fault.id);
  out.source_time_ns = stamp_ns;
  out.writer_incarnation = dds_layer::process_incarnation();
  out.scenario_time_s = scenario_time_s;
  out.speed = speed;
  copy_name(out.kind, std::string(scenario::to_string(fault.kind)));
  copy_name(out.target, fault.target.text());
  out.start_s = fault.start_s;
  out.end_s = fault.end_s;
  for (std::size_t k = 0; k < scenario::kParamCount; ++k) {
    out.parameters[k] = fault.params[k] * slot_scale(fault, k, metres_per_unit);
  }
  out.seed = fault.seed;
  out.fault_state = wire_state(fault.state(scenario_time_s));
  copy_name(out.description, fault.description);
}

scenario::Fault from_message(const mao_msg_Fault& m, const FaultContext& context) {
  scenario::Fault f;
  f.id = text_of(m.fault_id);
  const std::string kind = text_of(m.kind);
  const auto k = scenario::fault_kind_from(kind);
  if (!k) throw std::invalid_argument("unknown fault kind \"" + kind + "\"");
  f.kind = *k;
  f.target = scenario::parse_target(text_of(m.target), scenario::kind_spec(f.kind).target, context.radiator_names,
                                    context.axis_names);
  f.start_s = m.start_s;
  f.end_s = m.end_s;
  for (std::size_t s = 0; s < scenario::kParamCount; ++s) {
    f.params[s] = m.parameters[s] / slot_scale(f, s, context.metres_per_unit);
  }
  f.seed = m.seed;
  f.description = text_of(m.description);
  scenario::validate_faults({f}, context.radiator_names.size(), context.axis_names.size());
  return f;
}

bool same_definition(const scenario::Fault& a, const scenario::Fault& b) noexcept {
  if (a.id != b.id || a.kind != b.kind || a.target.text() != b.target.text() || a.start_s != b.start_s ||
      a.end_s != b.end_s || a.seed != b.seed) {
    return false;
  }
  for (std::size_t k = 0; k < scenario::kParamCount; ++k) {
    const bool both_nan = std::isnan(a.params[k]) && std::isnan(b.params[k]);
    if (!both_nan && a.params[k] != b.params[k]) return false;
  }
  return true;
}

dds_layer::QosPtr fault_qos() { return dds_layer::make_qos(dds_layer::QosProfile::kLatchedState); }


FaultBook::Heard FaultBook::accept(const mao_msg_Fault& m, std::string* why) {
  // The player's clock from the newest sample.
  if (m.source_time_ns >= clock_stamp_ns_ && std::isfinite(m.scenario_time_s) && std::isfinite(m.speed)) {
    clock_.anchor(m.scenario_time_s, m.speed, m.source_time_ns);
    clock_stamp_ns_ = m.source_time_ns;
  }
  scenario::Fault f;
  try {
    f = from_message(m, context_);
  } catch (const std::exception& e) {
    ++refused_;
    if (why != nullptr) *why = e.what();
    return Heard::kRefused;
  }
  std::size_t k = 0;
  while (k < faults_.size() && faults_[k].id != f.id) ++k;
  if (k == faults_.size()) {
    faults_.push_back(std::move(f));
    states_.push_back(m.fault_state);
    return Heard::kNew;
  }
  Heard heard = Heard::kSame;
  if (!same_definition(faults_[k], f)) {
    faults_[k] = std::move(f);
    heard = Heard::kChanged;
  } else if (states_[k] != m.fault_state) {
    heard = Heard::kStateChanged;
  }
  states_[k] = m.fault_state;
  return heard;
}

}  // namespace mao::service
