#pragma once
// The parts of a scenario file: its [[disturbance]] components and its
// [[fault]] entries, read against the profile the scenario drives. Internal
// to mao_config (scenario_file.cpp reads the file, disturbance_entry.cpp and
// fault_entry.cpp one entry each).

#include <Eigen/Dense>
#include <cstddef>
#include <map>
#include <string>

#include "config/toml_reader.hpp"
#include "control/telescope_profile.hpp"
#include "scenario/fault.hpp"
#include "scenario/scenario.hpp"

namespace mao::config::detail {

struct ScenarioContext {
  Eigen::Index m;
  double length_scale;  // scenario length unit -> profile length unit
  double duration_s;
  std::map<std::string, Eigen::VectorXd> directions;
};

// One [[disturbance]] entry, lengths in the profile's unit.
scenario::DisturbanceComponent read_component(TableReader& d, const ScenarioContext& ctx);

// One [[fault]] entry (scenario/fault.hpp): kind, target, window, the kind's
// parameters (kind_spec), an optional id, seed and description.
scenario::Fault read_fault(TableReader& f, std::size_t index, const ScenarioContext& ctx,
                           const control::TelescopeProfile& profile);

}  // namespace mao::config::detail
