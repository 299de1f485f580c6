#include "service/fault_feed.hpp"

#include <sstream>
#include <utility>

#include "config/loader.hpp"
#include "service/service_shell.hpp"

namespace mao::service {

FaultContext fault_context(const control::TelescopeProfile& profile) {
  return {profile.radiator_names, profile.axis_names, config::metres_per_unit(profile.length_unit)};
}

FaultFeed::FaultFeed(ServiceShell& shell, const control::TelescopeProfile& profile, Use use, std::string role,
                     scenario::FaultApplier mine)
    : shell_(shell),
      use_(use),
      role_(std::move(role)),
      mine_(mine),
      book_(fault_context(profile)),
      reader_(shell.dds(), {.sample = [this](const mao_msg_Fault& m) { on_fault(m); },
                            .taken =
                                [this] {
                                  if (std::exchange(changed_, false) && on_change_) on_change_();
                                },
                            .incompatible_qos =
                                [this](std::uint32_t policy) {
                                  shell_.log().error("fault reader: incompatible QoS (policy id {})", policy);
                                }},
              fault_qos()) {}

void FaultFeed::on_fault(const mao_msg_Fault& m) {
  std::string why;
  const FaultBook::Heard heard = book_.accept(m, &why);
  if (heard == FaultBook::Heard::kRefused) {
    if (book_.refused() == 1) {
      shell_.log().warn("mao_fault \"{}\" refused: {}", std::string(m.fault_id, strnlen(m.fault_id, sizeof m.fault_id)), why);
    }
    return;
  }
  if (heard == FaultBook::Heard::kSame) return;
  const auto it = std::find_if(book_.faults().begin(), book_.faults().end(), [&](const scenario::Fault& f) {
    return f.id == std::string(m.fault_id, strnlen(m.fault_id, sizeof m.fault_id));
  });
  const scenario::Fault& f = *it;
  if (heard != FaultBook::Heard::kStateChanged) changed_ = true;
  if (heard == FaultBook::Heard::kNew) {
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
  } else if (heard == FaultBook::Heard::kStateChanged && use_ == Use::kApply && f.applied_by() == mine_) {
    shell_.log().info("fault {}: {}", f.id, m.fault_state == mao_msg_FAULT_ACTIVE    ? "active"
                                             : m.fault_state == mao_msg_FAULT_CLEARED ? "cleared"
                                                                                 : "pending");
  }
}

std::string FaultFeed::detail() const {
  const auto refused = book_.refused();
  if (book_.faults().empty()) return refused > 0 ? "faults_refused=" + std::to_string(refused) : std::string();
  std::ostringstream s;
  if (use_ == Use::kObserve) {
    s << "faults_seen=" << book_.faults().size() << ", not applied";
  } else {
    int applied = 0, active = 0;
    for (std::size_t k = 0; k < book_.faults().size(); ++k) {
      if (book_.faults()[k].applied_by() != mine_) continue;
      ++applied;
      active += book_.states()[k] == mao_msg_FAULT_ACTIVE ? 1 : 0;
    }
    s << "faults=" << applied << "/" << book_.faults().size() << " active=" << active;
  }
  if (refused > 0) s << " faults_refused=" << refused;
  return s.str();
}

}  // namespace mao::service
