#pragma once
// Reading telescope profiles and scenarios from TOML files (toml++).
//
// A name without a '/' or ".toml" is looked up among the files embedded in
// the binary at build time (deploy/profiles/*.toml, deploy/scenarios/*.toml);
// anything else is a path. Every error is a ConfigError naming the file, key
// and value; unknown keys are errors too.

#include <string>
#include <vector>

#include "config/config_error.hpp"
#include "control/offset_schedule.hpp"
#include "control/telescope_profile.hpp"
#include "scenario/scenario.hpp"

namespace mao::config {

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
