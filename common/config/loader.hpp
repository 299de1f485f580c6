#pragma once
// Reading telescope profiles, scenarios and EPL offset schedules from TOML
// files (toml++): one module per file format, all included here.
//
//   profile_file.hpp          profiles (deploy/profiles/*.toml)
//   scenario_file.hpp         scenarios (deploy/scenarios/*.toml), with
//                             disturbance_entry.cpp and fault_entry.cpp
//   offset_schedule_file.hpp  EPL offset schedules (deploy/offsets/*.toml)
//   limits.hpp                the bounds on every number
//   control/length_unit.hpp   the `length_unit` key's type
//
// A name without a '/' or ".toml" is looked up among the files embedded in
// the binary at build time (deploy/profiles/*.toml, deploy/scenarios/*.toml);
// anything else is a path, which must name a regular file (a directory, a
// device or a fifo is refused as such). Every error is a ConfigError naming
// the file, key and value; unknown keys are errors too.

#include <string>
#include <vector>

#include "config/config_error.hpp"
#include "config/limits.hpp"
#include "config/offset_schedule_file.hpp"
#include "config/profile_file.hpp"
#include "config/scenario_file.hpp"
#include "control/length_unit.hpp"

namespace mao::config {

// Metres per unit of a profile's length unit as lengths travel on DDS:
// kArbitrary as metres (factor 1; control::wire_metres_per).
double metres_per_unit(control::LengthUnit length_unit);
// The same for a unit's name; throws ConfigError for an unknown one.
double metres_per_unit(const std::string& length_unit);

std::vector<std::string> embedded_profile_names();
std::vector<std::string> embedded_scenario_names();

}  // namespace mao::config
