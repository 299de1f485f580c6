#pragma once
// A strict reader over one toml++ table: every key read is marked, finish()
// rejects the keys nobody asked for, and every failure is a ConfigError with
// the file, the dotted key, the value as written and the source position.
// Internal to mao_config.

#include <Eigen/Dense>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

#include "config/config_error.hpp"

namespace mao::config::detail {

// The text of the file at `path`, which must be a regular file (a directory,
// device, fifo or socket is refused as such); `kind` names it in errors
// ("profile", "site").
std::string read_regular_file(const std::string& path, const char* kind);
// toml++'s parse, a syntax error as a ConfigError with its position.
toml::table parse_toml(const std::string& text, const std::string& source);

// The value of a node as it would be written in TOML, for messages.
std::string value_text(const toml::node& node);

class TableReader {
 public:
  TableReader(const toml::table& table, std::string file, std::string path);

  bool has(std::string_view key) const;
  const toml::node* node(std::string_view key);  // marks the key; nullptr if absent
  const toml::node& required_node(std::string_view key);

  std::string string(std::string_view key);
  std::optional<std::string> optional_string(std::string_view key);
  // An array of strings; empty when the key is absent.
  std::vector<std::string> strings(std::string_view key);
  // One of `allowed`.
  std::string choice(std::string_view key, const std::vector<std::string>& allowed);
  bool boolean(std::string_view key, bool fallback);

  // A finite number within +-kMaxMagnitude (limits.hpp): NaN, +-inf and
  // larger numbers are refused with the reason.
  double number(std::string_view key);
  std::optional<double> optional_number(std::string_view key);
  // The same, or +inf where it means "no limit" / "never ends" (e.g.
  // travel_limit, end_s); -inf and NaN are refused.
  double number_or_infinity(std::string_view key);
  std::optional<double> optional_number_or_infinity(std::string_view key);
  std::uint64_t unsigned_integer(std::string_view key, std::uint64_t fallback);

  // Array of numbers; expected_size < 0 accepts any non-empty length.
  Eigen::VectorXd vector(std::string_view key, Eigen::Index expected_size = -1);
  Eigen::VectorXd vector_from(const toml::node& node, std::string_view key,
                              Eigen::Index expected_size = -1);

  std::optional<TableReader> optional_table(std::string_view key);
  TableReader table(std::string_view key);
  std::vector<TableReader> array_of_tables(std::string_view key, bool required);

  // Rejects every key not read, naming it and the known keys.
  void finish() const;

  [[noreturn]] void fail(std::string_view key, const toml::node* at, const std::string& reason) const;
  [[noreturn]] void fail_table(const std::string& reason) const;

  const std::string& file() const noexcept { return file_; }
  std::string key_path(std::string_view key) const;
  const toml::table& raw() const noexcept { return table_; }

 private:
  double number_from(const toml::node& node, std::string_view key, bool infinity_allowed = false) const;

  const toml::table& table_;
  std::string file_;
  std::string path_;
  std::set<std::string, std::less<>> used_;
  mutable std::set<std::string, std::less<>> asked_;  // every key looked for
};

// Number checks used by the loaders; `rule` completes "must be ...".
void require_positive(TableReader& reader, std::string_view key, double value);
void require_non_negative(TableReader& reader, std::string_view key, double value);
// |value| <= kMaxMagnitude, for a number derived from the key's (a length
// converted to the profile's unit, a ramp's reach); `what` says how it was
// derived, for the message.
void require_magnitude(TableReader& reader, std::string_view key, double value, const std::string& what);

}  // namespace mao::config::detail
