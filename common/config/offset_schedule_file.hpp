#pragma once
// The EPL offset schedule ("manual focus offset") for the controller, from a
// TOML file (see deploy/offsets/example.toml): length_unit, then [[offset]]
// entries with `from` (a TOML date-time with its UTC offset, e.g.
// 2026-12-13T19:00:00+09:00) and `epl` (an inline table radiator name ->
// offset; radiators not named get 0), times increasing. Converted to the
// profile's length unit.

#include <string>

#include "config/config_error.hpp"
#include "config/limits.hpp"
#include "control/offset_schedule.hpp"
#include "control/telescope_profile.hpp"

namespace mao::config {

control::OffsetSchedule load_offset_schedule(const std::string& path, const control::TelescopeProfile& profile);
control::OffsetSchedule parse_offset_schedule(const std::string& text, const std::string& source,
                                              const control::TelescopeProfile& profile);

}  // namespace mao::config
