#pragma once
// How a service names its axes and radiators in its status detail, so that
// maoctl maps a value an operator types per axis or per radiator
// (`--offsets Z=-0.0102,X=0.01275`) to the order of the profile the running
// service loaded, and never by position (README, "Operating it"):
//   actuator:   axes=Z,X step_max_m=0.0003,0.000375
//   controller: axes=Z,X radiators=c,t,r,b,l
// The keys lead the service's part of the detail, so a long detail is never
// cut through them (service/roster.hpp, join_detail). Names are the
// profile's: unique, letters, digits, '_', '-' and '.' only (the profile
// loader's rule, config/parse_common.cpp). Standard library only.

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mao::node {

inline constexpr std::string_view kAxesKey = "axes";
inline constexpr std::string_view kRadiatorsKey = "radiators";
inline constexpr std::string_view kStepMaxKey = "step_max_m";

// "key=a,b,c".
inline std::string names_entry(std::string_view key, const std::vector<std::string>& names) {
  std::string s(key);
  s += '=';
  for (std::size_t i = 0; i < names.size(); ++i) s += (i == 0 ? "" : ",") + names[i];
  return s;
}

// "key=v1,v2" with each value to 12 significant digits (a limit converted
// to metres shows as 0.0003, not 0.00030000000000000003; "inf": none).
template <class Vector>
std::string values_entry(std::string_view key, const Vector& values) {
  std::string s(key);
  s += '=';
  for (long i = 0; i < static_cast<long>(values.size()); ++i) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.12g", static_cast<double>(values[i]));
    s += (i == 0 ? "" : ",") + std::string(buffer);
  }
  return s;
}

// The value of `key` in a space-separated key=value detail; nullopt if absent.
inline std::optional<std::string> detail_value(std::string_view detail, std::string_view key) {
  for (std::size_t at = 0; at < detail.size();) {
    const std::size_t end = std::min(detail.find(' ', at), detail.size());
    const std::string_view token = detail.substr(at, end - at);
    if (token.size() > key.size() && token.substr(0, key.size()) == key && token[key.size()] == '=') {
      return std::string(token.substr(key.size() + 1));
    }
    at = end + 1;
  }
  return std::nullopt;
}

// "a,b,c" -> {"a", "b", "c"}; "" -> {}.
inline std::vector<std::string> split_list(std::string_view list) {
  std::vector<std::string> out;
  if (list.empty()) return out;
  for (std::size_t at = 0;;) {
    const std::size_t comma = list.find(',', at);
    out.emplace_back(list.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    if (comma == std::string_view::npos) return out;
    at = comma + 1;
  }
}

}  // namespace mao::node
