#include "service/fault_feed.hpp"

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/topics.hpp"
#include "service/service_shell.hpp"

namespace mao::service {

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
                double scenario_time_s, double speed, mao_msg_Fault& out) {
  out = mao_msg_Fault{};
  copy_name(out.telescope_id, telescope_id);
  copy_name(out.fault_id, fault.id);
  out.source_time_ns = now_ns();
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
  out.state = wire_state(fault.state(scenario_time_s));
  copy_name(out.description, fault.description);
}

scenario::Fault from_message(const mao_msg_Fault& m, const control::TelescopeProfile& profile) {
  scenario::Fault f;
  f.id = text_of(m.fault_id);
  const std::string kind = text_of(m.kind);
  const auto k = scenario::fault_kind_from(kind);
  if (!k) throw std::invalid_argument("unknown fault kind \"" + kind + "\"");
  f.kind = *k;
  f.target = scenario::parse_target(text_of(m.target), scenario::kind_spec(f.kind).target, profile.radiator_names,
                                    profile.axis_names);
  f.start_s = m.start_s;
  f.end_s = m.end_s;
  const double metres_per_unit = config::metres_per_unit(profile.length_unit);
  for (std::size_t s = 0; s < scenario::kParamCount; ++s) f.params[s] = m.parameters[s] / slot_scale(f, s, metres_per_unit);
  f.seed = m.seed;
  f.description = text_of(m.description);
  scenario::validate_faults({f}, static_cast<std::size_t>(profile.radiator_count()),
                            static_cast<std::size_t>(profile.axis_count()));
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

FaultFeed::FaultFeed(ServiceShell& shell, const control::TelescopeProfile& profile, Use use, std::string role,
                     scenario::FaultApplier mine)
    : shell_(shell),
      profile_(profile),
      use_(use),
      role_(std::move(role)),
      mine_(mine),
      topic_(shell.participant(), mao_msg_Fault_desc, dds_layer::kTopicFault),
      events_(shell.dispatcher(), {.on_data = [this] { on_data(); },
                                   .on_deadline_missed = {},
                                   .on_incompatible_qos =
                                       [this](std::uint32_t policy) {
                                         shell_.log().error("fault reader: incompatible QoS (policy id {})", policy);
                                       },
                                   .on_matched = {},
                                   .on_liveliness = {}}),
      reader_(shell.participant(), topic_, fault_qos().get(), events_.listener()) {}

void FaultFeed::on_data() {
  bool changed = false;
  reader_.take_each([&](const mao_msg_Fault& m) {
    if (!shell_.ours(m.telescope_id)) return;
    // The player's clock from the newest sample.
    if (m.source_time_ns >= clock_stamp_ns_ && std::isfinite(m.scenario_time_s) && std::isfinite(m.speed)) {
      clock_.anchor(m.scenario_time_s, m.speed, m.source_time_ns);
      clock_stamp_ns_ = m.source_time_ns;
    }
    scenario::Fault f;
    try {
      f = from_message(m, profile_);
    } catch (const std::exception& e) {
      if (refused_++ == 0) shell_.log().warn("mao_fault \"{}\" refused: {}", text_of(m.fault_id), e.what());
      return;
    }
    std::size_t k = 0;
    while (k < faults_.size() && faults_[k].id != f.id) ++k;
    if (k == faults_.size()) {
      faults_.push_back(f);
      states_.push_back(m.state);
      changed = true;
      if (use_ == Use::kObserve) {
        if (!logged_) {
          shell_.log().warn("fault {} seen on mao_fault: not applied ({} is a production path; faults are applied by "
                            "the simulated parts only)",
                            f.summary(), role_);
          logged_ = true;
        }
      } else if (f.applied_by() == mine_) {
        shell_.log().info("fault {}: applied here (the {})", f.summary(), role_);
      } else {
        shell_.log().info("fault {}: not this part's (applied by the {})", f.summary(), scenario::to_string(f.applied_by()));
      }
    } else {
      if (!same_definition(faults_[k], f)) {
        faults_[k] = f;
        changed = true;
      }
      if (states_[k] != m.state && use_ == Use::kApply && f.applied_by() == mine_) {
        shell_.log().info("fault {}: {}", f.id, m.state == mao_msg_FAULT_ACTIVE    ? "active"
                                                 : m.state == mao_msg_FAULT_CLEARED ? "cleared"
                                                                                     : "pending");
      }
      states_[k] = m.state;
    }
  });
  if (changed && on_change_) on_change_();
}

std::string FaultFeed::detail() const {
  if (faults_.empty()) return refused_ > 0 ? "faults_refused=" + std::to_string(refused_) : std::string();
  std::ostringstream s;
  if (use_ == Use::kObserve) {
    s << "faults_seen=" << faults_.size() << ", not applied";
  } else {
    int applied = 0, active = 0;
    for (std::size_t k = 0; k < faults_.size(); ++k) {
      if (faults_[k].applied_by() != mine_) continue;
      ++applied;
      active += states_[k] == mao_msg_FAULT_ACTIVE ? 1 : 0;
    }
    s << "faults=" << applied << "/" << faults_.size() << " active=" << active;
  }
  if (refused_ > 0) s << " faults_refused=" << refused_;
  return s.str();
}

}  // namespace mao::service
