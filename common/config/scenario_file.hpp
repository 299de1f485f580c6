#pragma once
// Scenarios from TOML (deploy/scenarios/*.toml; README, "Scenarios" and
// "Faults in scenario files"). Every error is a ConfigError naming the file,
// key and value; number bounds in config/limits.hpp.

#include <string>

#include "config/config_error.hpp"
#include "config/limits.hpp"
#include "control/telescope_profile.hpp"
#include "scenario/scenario.hpp"

namespace mao::config {

// The scenario is checked against the profile it will drive (radiator count,
// length unit) and its lengths converted to the profile's unit. A name
// without a '/' or ".toml" is one of the embedded scenarios.
scenario::Scenario load_scenario(const std::string& name_or_path,
                                 const control::TelescopeProfile& profile);
scenario::Scenario parse_scenario(const std::string& text, const std::string& source,
                                  const control::TelescopeProfile& profile);

}  // namespace mao::config
