#pragma once
// What the sensor bridge says of its VDIF input (pure: std only): one state
// with its reason, judged afresh at every check from what the correlator
// source saw since the previous one (README, "When data is late").
//
//   refusing  spectra refused for their time since the previous check
//   dropping  datagrams dropped as backlog since the previous check
//   silent    no datagram stored into a spectrum for more than 1.5 periods
//             (checked every quarter period, so said within two periods of
//             the last datagram); or none at all max(2 periods, 2 s) after
//             start. The reason says since when, and what did arrive if
//             nothing of it was usable (e.g. a stream of another integration
//             length)
//   ok        a spectrum accepted since the previous check
//   waiting   nothing accepted yet, and not yet silent
//
// In that order: the first that holds is the state. With no news (nothing
// refused, dropped or accepted, not silent) the previous state stands, so a
// refused stream that stops is not "accepted again": it stays refusing until
// it is silent. Each state is its own reason: a backlog drop or silence
// after a refusal replaces the refusal's reason.

#include <cstdint>
#include <optional>
#include <string>

namespace mao::services {

enum class VdifState : std::uint8_t { kWaiting, kOk, kRefusing, kDropping, kSilent };
// "waiting", "ok", "refusing", "dropping", "silent" (the status detail's vdif=).
const char* to_string(VdifState state) noexcept;
// Whether the state is input trouble (input_late with its reason).
inline bool late(VdifState state) noexcept {
  return state == VdifState::kRefusing || state == VdifState::kDropping || state == VdifState::kSilent;
}

struct VdifObservation {
  VdifState previous = VdifState::kWaiting;
  double period_s = 0.5;
  double since_start_s = 0.0;
  std::optional<double> quiet_s;  // since the last datagram stored into a spectrum; nullopt: none yet
  bool accepted_since = false;    // a spectrum accepted since the previous check
  std::string refusal;            // refused since the previous check (empty: none)
  std::string backlog;            // dropped as backlog since the previous check (empty: none)
  std::string unusable;           // what arrived since the last usable datagram, none usable (empty: nothing)
  std::string quiet_since_utc;    // when the quiet began, e.g. "2026-12-22T06:58:01.234Z"
  std::string endpoint;           // where the bridge listens
};

struct VdifCondition {
  VdifState state = VdifState::kWaiting;
  std::string reason;  // empty for ok and waiting
};

VdifCondition classify_vdif(const VdifObservation& o);

// How long without a stored datagram is silence, in periods; how often the
// bridge checks, in periods.
inline constexpr double kVdifSilentPeriods = 1.5;
inline constexpr double kVdifCheckPeriods = 0.25;

}  // namespace mao::services
