#include "config/parse_common.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <string_view>

namespace mao::config::detail {

control::LengthUnit read_length_unit(TableReader& reader) {
  std::vector<std::string> names;
  for (control::LengthUnit u : control::kLengthUnits) names.emplace_back(control::to_string(u));
  return *control::length_unit_from(reader.choice("length_unit", names));
}

double length_scale_to(TableReader& reader, const control::TelescopeProfile& profile, const std::string& hint) {
  const control::LengthUnit unit = read_length_unit(reader);
  const auto scale = control::conversion_factor(unit, profile.length_unit);
  if (!scale) {
    reader.fail("length_unit", reader.raw().get("length_unit"),
                std::string("cannot be converted to the profile's length unit \"") +
                    control::to_string(profile.length_unit) + "\" (profile '" + profile.name + "')" + hint);
  }
  return *scale;
}

void require_unique(TableReader& reader, const std::vector<std::string>& names, const std::string& what) {
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (!seen.insert(n).second) reader.fail_table(what + " name \"" + n + "\" is used twice");
    // An operator types values by these names (maoctl: NAME=VALUE,...), and
    // services list them in their status detail (node/axis_names.hpp).
    const bool plain = !n.empty() && std::all_of(n.begin(), n.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
    });
    if (!plain) {
      reader.fail_table(what + " name \"" + n + "\": use letters, digits, '_', '-' and '.' only");
    }
  }
}

namespace {

bool is_name(const std::string& name_or_path) {
  return name_or_path.find('/') == std::string::npos &&
         (name_or_path.size() < 5 || name_or_path.substr(name_or_path.size() - 5) != ".toml");
}

}  // namespace

NamedText read_named(const std::string& name_or_path, const std::vector<EmbeddedFile>& embedded, const char* kind) {
  if (is_name(name_or_path)) {
    for (const auto& f : embedded) {
      if (f.name == name_or_path) return {std::string(f.text), "embedded:" + name_or_path};
    }
    std::string known;
    for (const auto& f : embedded) known += (known.empty() ? "" : ", ") + std::string(f.name);
    throw ConfigError(name_or_path, "", "",
                      std::string("no ") + kind + " of that name (known: " + known +
                          "); give a path to a .toml file for others");
  }
  return {read_regular_file(name_or_path, kind), name_or_path};
}

}  // namespace mao::config::detail
