#pragma once
// Command-line parsing for every mao program, one behaviour: --help prints
// and exits 0; a bad option, value or configuration-file key prints
// "<program>: <what was wrong>" and exits 2 (header-only).

#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <ostream>
#include <string>

namespace mao::cli {

// CLI11's wording for a --config file, made to name the key plainly.
inline std::string config_message(const CLI::ConfigError& e) {
  const std::string what = e.what();
  const std::string extras = "INI was not able to parse ";
  if (what.rfind(extras, 0) == 0) {
    return "--config: unknown key '" + what.substr(extras.size()) +
           "' (keys are the long option names without the dashes; see --help)";
  }
  return "--config: " + what;
}

// Parses; then runs `check` (cross-option checks that throw
// CLI::ValidationError). Returns nullopt to go on, else the exit code.
inline std::optional<int> parse_or_exit(CLI::App& app, int argc, const char* const* argv, const char* program,
                                        std::ostream& out, std::ostream& err,
                                        const std::function<void()>& check = {}) {
  try {
    app.parse(argc, argv);
    if (check) check();
  } catch (const CLI::ConfigError& e) {
    err << program << ": " << config_message(e) << "\n";
    return 2;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      app.exit(e, out, err);
      return 0;
    }
    err << program << ": " << e.what() << "\n";
    return 2;
  }
  return std::nullopt;
}

// A telescope id fits the IDL's 32-byte key: 1 to 31 characters.
inline void check_telescope_id(const std::string& id, const char* option = "--telescope") {
  if (id.empty() || id.size() > 31) {
    throw CLI::ValidationError(option, "'" + id + "' must have 1 to 31 characters");
  }
}

}  // namespace mao::cli
