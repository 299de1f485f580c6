#pragma once
// An instance's settings as mao-site writes them (<host>/instances/<name>.env,
// the systemd EnvironmentFile): the binary, CYCLONEDDS_URI and MAO_ARGS split
// on blanks, as systemd splits $MAO_ARGS.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace mao::testing {

struct InstanceEnv {
  std::string binary, uri;
  std::vector<std::string> args;
};

inline InstanceEnv read_instance_env(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("no instance file " + file.string());
  InstanceEnv out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string value = line.substr(eq + 1);
    if (value.size() >= 2 && value.front() == '"') value = value.substr(1, value.size() - 2);
    const std::string key = line.substr(0, eq);
    if (key == "MAO_BINARY") out.binary = value;
    if (key == "CYCLONEDDS_URI") out.uri = value;
    if (key == "MAO_ARGS") {
      std::istringstream words(value);
      for (std::string w; words >> w;) out.args.push_back(w);
    }
  }
  return out;
}

// The value after `option` replaced (the option must be there).
inline void replace_option(std::vector<std::string>& args, const std::string& option, const std::string& value) {
  for (std::size_t k = 0; k + 1 < args.size(); ++k) {
    if (args[k] == option) {
      args[k + 1] = value;
      return;
    }
  }
  throw std::runtime_error("no " + option + " in the instance's arguments");
}

}  // namespace mao::testing
