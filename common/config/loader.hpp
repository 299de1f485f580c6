#pragma once
// Reading telescope profiles and scenarios from TOML files (toml++).
//
// A name without a '/' or ".toml" is looked up among the files embedded in
// the binary at build time (deploy/profiles/*.toml, deploy/scenarios/*.toml);
// anything else is a path, which must name a regular file (a directory, a
// device or a fifo is refused as such). Every error is a ConfigError naming
// the file, key and value; unknown keys are errors too.
//
// Numbers: every number in a profile, a scenario or an offset schedule is
// finite and within +-kMaxMagnitude (1e9), except where +inf means "no
// limit" or "never ends" (travel_limit, step_max, a disturbance's end_s).
// The bound is far above any real value of the loop (gains, lengths in m, mm
// or um, times in s, frequencies in Hz) and far below overflow: the loop
// multiplies a handful of such numbers (a gain by an error by a period, an
// amplitude by a direction by a unit scale of at most 1e6, 2 pi f t), and
// (1e9)^8 = 1e72 is still finite. Derived numbers are held to the same bound:
// each scenario component's largest entry of w (amplitude, ramp reach
// rate x time or rms, times its direction, in the profile's unit). A von
// Karman series has at most kMaxSeriesSamples samples (duration /
// sample_interval_s) and kMaxSeriesComponents sinusoids.

#include <cstdint>
#include <string>
#include <vector>

#include "config/config_error.hpp"
#include "control/offset_schedule.hpp"
#include "control/telescope_profile.hpp"
#include "scenario/scenario.hpp"

namespace mao::config {

inline constexpr double kMaxMagnitude = 1e9;
inline constexpr double kMaxSeriesSamples = 1e7;       // 80 MB per series
inline constexpr std::uint64_t kMaxSeriesComponents = 100'000;

control::TelescopeProfile load_profile(const std::string& name_or_path);
// Parses profile text; `source` names it in errors.
control::TelescopeProfile parse_profile(const std::string& text, const std::string& source);

// The scenario is checked against the profile it will drive (radiator count,
// length unit) and its lengths converted to the profile's unit.
scenario::Scenario load_scenario(const std::string& name_or_path,
                                 const control::TelescopeProfile& profile);
scenario::Scenario parse_scenario(const std::string& text, const std::string& source,
                                  const control::TelescopeProfile& profile);

// The EPL offset schedule ("manual focus offset") for the controller, from a
// TOML file (see deploy/offsets/example.toml): length_unit, then [[offset]]
// entries with `from` (a TOML date-time with its UTC offset, e.g.
// 2026-12-13T19:00:00+09:00) and `epl` (an inline table radiator name ->
// offset; radiators not named get 0), times increasing. Converted to the
// profile's length unit.
control::OffsetSchedule load_offset_schedule(const std::string& path, const control::TelescopeProfile& profile);
control::OffsetSchedule parse_offset_schedule(const std::string& text, const std::string& source,
                                              const control::TelescopeProfile& profile);

// Metres per unit of a profile's length unit; "arbitrary" travels on DDS as
// metres (factor 1). Throws ConfigError for an unknown unit.
double metres_per_unit(const std::string& length_unit);

std::vector<std::string> embedded_profile_names();
std::vector<std::string> embedded_scenario_names();

}  // namespace mao::config
