#pragma once
// What the profile, scenario and offset-schedule readers share: the
// `length_unit` key, unique names, a file found by name among the embedded
// ones or by path. Internal to mao_config.

#include <string>
#include <vector>

#include "config/embedded.hpp"
#include "config/toml_reader.hpp"
#include "control/length_unit.hpp"
#include "control/telescope_profile.hpp"

namespace mao::config::detail {

// The table's `length_unit` (required): one of control::kLengthUnits by name,
// else a ConfigError listing them.
control::LengthUnit read_length_unit(TableReader& reader);

// The factor from the table's `length_unit` (required) to `profile`'s unit;
// a ConfigError naming both when they do not convert (kArbitrary and a
// physical unit), with `hint` appended to the reason.
double length_scale_to(TableReader& reader, const control::TelescopeProfile& profile, const std::string& hint);

// Fails the table when a name occurs twice: "<what> name \"x\" is used twice".
void require_unique(TableReader& reader, const std::vector<std::string>& names, const std::string& what);

struct NamedText {
  std::string text;
  std::string source;  // "embedded:<name>" or the path
};
// A name without a '/' or ".toml" is looked up among `embedded` (a
// ConfigError lists the known ones); anything else is read as a regular file.
NamedText read_named(const std::string& name_or_path, const std::vector<EmbeddedFile>& embedded, const char* kind);

}  // namespace mao::config::detail
