#pragma once
// The one error type of the configuration layer. Its message names the file,
// the key (a dotted path such as "axis[1].proportional_gain"), the offending
// value and what was expected, in the form
//   <file>:<line>:<column>: <key> = <value>: <reason>

#include <stdexcept>
#include <string>

namespace mao::config {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, std::string value, std::string reason,
              int line = 0, int column = 0);

  const std::string& file() const noexcept { return file_; }
  const std::string& key() const noexcept { return key_; }
  const std::string& value() const noexcept { return value_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_, key_, value_, reason_;
};

}  // namespace mao::config
