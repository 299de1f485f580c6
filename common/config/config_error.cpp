#include "config/config_error.hpp"

namespace mao::config {

namespace {
std::string compose(const std::string& file, const std::string& key, const std::string& value,
                    const std::string& reason, int line, int column) {
  std::string out = file;
  if (line > 0) {  // appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on ":" + to_string(...)
    out += ':';
    out += std::to_string(line);
    out += ':';
    out += std::to_string(column);
  }
  out += ": ";
  if (!key.empty()) {
    out += key;
    if (!value.empty()) out += " = " + value;
    out += ": ";
  }
  return out + reason;
}
}  // namespace

ConfigError::ConfigError(std::string file, std::string key, std::string value, std::string reason,
                         int line, int column)
    : std::runtime_error(compose(file, key, value, reason, line, column)),
      file_(std::move(file)),
      key_(std::move(key)),
      value_(std::move(value)),
      reason_(std::move(reason)) {}

}  // namespace mao::config
