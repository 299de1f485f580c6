#pragma once
// Telescope profiles from TOML (deploy/profiles/*.toml; README, "Profiles").
// Every error is a ConfigError naming the file, key and value; unknown keys
// are errors too; number bounds in config/limits.hpp.

#include <string>

#include "config/config_error.hpp"
#include "config/limits.hpp"
#include "control/telescope_profile.hpp"

namespace mao::config {

// A name without a '/' or ".toml" is one of the profiles embedded in the
// binary (deploy/profiles/*.toml); anything else is a path, which must name
// a regular file.
control::TelescopeProfile load_profile(const std::string& name_or_path);
// Parses profile text; `source` names it in errors.
control::TelescopeProfile parse_profile(const std::string& text, const std::string& source);

}  // namespace mao::config
