#include "services/mao_sensor_bridge/vdif_condition.hpp"

#include <algorithm>

namespace mao::services {

const char* to_string(VdifState state) noexcept {
  switch (state) {
    case VdifState::kWaiting: return "waiting";
    case VdifState::kOk: return "ok";
    case VdifState::kRefusing: return "refusing";
    case VdifState::kDropping: return "dropping";
    case VdifState::kSilent: return "silent";
  }
  return "?";
}

VdifCondition classify_vdif(const VdifObservation& o) {
  const std::string on = " on " + o.endpoint;
  const auto with_unusable = [&](std::string why) {
    return o.unusable.empty() ? why : why + ": " + o.unusable;
  };
  if (!o.refusal.empty()) return {VdifState::kRefusing, o.refusal + on};
  if (!o.backlog.empty()) return {VdifState::kDropping, o.backlog + on};
  if (!o.quiet_s) {
    if (o.since_start_s > std::max(2.0 * o.period_s, 2.0)) {
      return {VdifState::kSilent,
              with_unusable("no VDIF spectra yet" + on + (o.unusable.empty() ? ": nothing received" : ""))};
    }
    return {VdifState::kWaiting, {}};
  }
  if (*o.quiet_s > kVdifSilentPeriods * o.period_s) {
    return {VdifState::kSilent, with_unusable("no VDIF spectra since " + o.quiet_since_utc + on)};
  }
  if (o.accepted_since) return {VdifState::kOk, {}};
  // No news: what was said stands (a refused stream that stops is silent
  // once its quiet is long enough, never "ok" meanwhile).
  return {o.previous, {}};
}

}  // namespace mao::services
