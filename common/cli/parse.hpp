#pragma once
// Command-line parsing for every mao program, one behaviour: --help prints
// and exits 0; a bad option, value or configuration-file key prints
// "<program>: <what was wrong>" and exits 2 (header-only). A bad key or
// value in a service's --config file is named as "<file>:<line>: <key>: why".
// Numeric options are declared with cli::number_option (number_option.hpp).

#include <CLI/CLI.hpp>

#include <fstream>
#include <functional>
#include <optional>
#include <ostream>
#include <string>

namespace mao::cli {

// The 1-based line of `file` (a --config file: TOML, key = value) that sets
// `key`, or 0 when none does.
inline int config_line(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    std::size_t at = line.find_first_not_of(" \t");
    if (at == std::string::npos) continue;
    const bool quoted = line[at] == '"' || line[at] == '\'';
    if (quoted) ++at;
    if (line.compare(at, key.size(), key) != 0) continue;
    at += key.size() + (quoted ? 1 : 0);
    at = line.find_first_not_of(" \t", at);
    if (at != std::string::npos && line[at] == '=') return number;
  }
  return 0;
}

// "<file>:<line>: <key>" (or "<file>: <key>" when the line is not found).
inline std::string config_place(const std::string& file, const std::string& key) {
  const int line = config_line(file, key);
  return file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key;
}

// The --config file given on the command line, or "".
inline std::string config_file(const CLI::App& app) {
  const CLI::Option* config = app.get_config_ptr();
  if (config == nullptr || config->count() == 0) return {};
  return config->as<std::string>();
}

// CLI11's wording for a --config file, made to name the file, line and key.
inline std::string config_message(const CLI::ConfigError& e, const std::string& file) {
  const std::string what = e.what();
  const std::string extras = "INI was not able to parse ";
  if (what.rfind(extras, 0) == 0) {
    return config_place(file, what.substr(extras.size())) +
           ": unknown key (keys are the long option names without the dashes; see --help)";
  }
  return "--config " + file + ": " + what;
}

// An error about option --NAME ("--NAME: why", CLI11's form) whose value came
// from the --config file (the command line did not give --NAME: it wins over
// the file) said as "<file>:<line>: NAME: why"; else "".
inline std::string config_value_message(const CLI::App& app, const std::string& what, int argc,
                                        const char* const* argv) {
  const std::string file = config_file(app);
  if (file.empty() || what.rfind("--", 0) != 0) return {};
  const auto colon = what.find(": ");
  if (colon == std::string::npos) return {};
  const std::string option = what.substr(0, colon);
  if (app.get_option_no_throw(option) == nullptr) return {};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == option || arg.rfind(option + "=", 0) == 0) return {};  // from the command line
  }
  return config_place(file, option.substr(2)) + what.substr(colon);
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
    err << program << ": " << config_message(e, config_file(app)) << "\n";
    return 2;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      app.exit(e, out, err);
      return 0;
    }
    const std::string from_file = config_value_message(app, e.what(), argc, argv);
    err << program << ": " << (from_file.empty() ? std::string(e.what()) : from_file) << "\n";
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
