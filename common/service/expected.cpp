#include "service/expected.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace mao::service {

const std::vector<std::string>& default_expected_components() {
  static const std::vector<std::string> names{"actuator", "controller", "homology", "scenario-player",
                                              "sensor-bridge"};
  return names;
}

std::vector<std::string> parse_expected_components(const std::string& list) {
  if (list == "none") return {};
  std::vector<std::string> names;
  std::stringstream in(list);
  std::size_t position = 0;
  for (std::string name; std::getline(in, name, ',');) {
    ++position;
    const auto bad = [&](const std::string& why) {
      return std::invalid_argument("--expect: entry " + std::to_string(position) + " '" + name + "' " + why +
                                   " (expected: component names separated by commas, or none)");
    };
    if (name.empty()) throw bad("is empty");
    if (name.size() > 31) throw bad("is longer than 31 characters");
    if (name.front() == '-') throw bad("starts with '-'");
    const auto invalid = std::find_if_not(name.begin(), name.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
    });
    if (invalid != name.end()) throw bad("has a character other than a-z, 0-9 or '-'");
    if (std::find(names.begin(), names.end(), name) != names.end()) throw bad("is given twice");
    names.push_back(name);
  }
  if (names.empty() || (!list.empty() && list.back() == ',')) {
    throw std::invalid_argument("--expect: '" + list + "' has an empty entry (component names separated by commas, or none)");
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> missing_components(const std::vector<std::string>& expected,
                                            const std::set<std::string>& heard) {
  std::vector<std::string> missing;
  for (const auto& name : expected) {
    if (heard.count(name) == 0) missing.push_back(name);
  }
  return missing;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace mao::service
