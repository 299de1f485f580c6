#pragma once
// A file's text for the tests (e.g. a shipped scenario to append faults to).

#include <fstream>
#include <sstream>
#include <string>

namespace mao::testing {

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A file under deploy/ of the source tree, e.g. "scenarios/paper-fast.toml".
inline std::string deploy_file(const std::string& relative) {
  return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/" + relative);
}

}  // namespace mao::testing
