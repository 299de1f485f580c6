#include "config/loader.hpp"

#include "config/embedded.hpp"

namespace mao::config {

double metres_per_unit(control::LengthUnit length_unit) { return control::wire_metres_per(length_unit); }

double metres_per_unit(const std::string& length_unit) {
  const auto unit = control::length_unit_from(length_unit);
  if (!unit) throw ConfigError("", "length_unit", "\"" + length_unit + "\"", "unknown length unit");
  return metres_per_unit(*unit);
}

std::vector<std::string> embedded_profile_names() {
  std::vector<std::string> out;
  for (const auto& f : detail::embedded_profiles()) out.emplace_back(f.name);
  return out;
}

std::vector<std::string> embedded_scenario_names() {
  std::vector<std::string> out;
  for (const auto& f : detail::embedded_scenarios()) out.emplace_back(f.name);
  return out;
}

}  // namespace mao::config
