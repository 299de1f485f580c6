#include "config/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>
#include <sstream>

#include "config/limits.hpp"

namespace mao::config::detail {

namespace {
void position_of(const toml::node* node, int& line, int& column) {
  line = 0;
  column = 0;
  if (node == nullptr) return;
  line = static_cast<int>(node->source().begin.line);
  column = static_cast<int>(node->source().begin.column);
}
// Levenshtein distance, for "did you mean" hints on short keys.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Why a number read from a file is refused, or nullptr: NaN, infinities
// (but +inf where it means no limit) and magnitudes beyond kMaxMagnitude.
const char* number_problem(double v, bool infinity_allowed) {
  if (std::isnan(v)) return "must be a number, not NaN";
  if (std::isinf(v)) {
    if (infinity_allowed && v > 0.0) return nullptr;
    return infinity_allowed ? "must be finite or inf (no limit), not -inf" : "must be finite";
  }
  if (std::abs(v) > kMaxMagnitude) {
    return "must be within +-1e9 (a larger number is a mistake and could overflow the loop's arithmetic)";
  }
  return nullptr;
}

}  // namespace

// The text of the file at `path`, which must be a regular file: a directory
// (or a device, a fifo, a socket) is refused as such, not read as an empty
// profile that then lacks its first key.
std::string read_regular_file(const std::string& path, const char* kind) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found) {
    throw ConfigError(path, "", "", std::string("cannot open ") + kind + " file: no such file");
  }
  if (ec) throw ConfigError(path, "", "", std::string("cannot open ") + kind + " file (" + ec.message() + ")");
  const std::string a_kind = std::string(std::string_view("AEIOU").find(kind[0]) != std::string_view::npos ? "an " : "a ") +
                             kind + " file";
  if (std::filesystem::is_directory(status)) throw ConfigError(path, "", "", "is a directory, not " + a_kind);
  if (!std::filesystem::is_regular_file(status)) {
    throw ConfigError(path, "", "", "is not a regular file (a device, fifo or socket), not " + a_kind);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", "", std::string("cannot open ") + kind + " file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConfigError(path, "", "", std::string("cannot read ") + kind + " file");
  return buffer.str();
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source, "", "", std::string("TOML syntax error: ") + std::string(e.description()),
                      static_cast<int>(e.source().begin.line),
                      static_cast<int>(e.source().begin.column));
  }
}

std::string value_text(const toml::node& node) {
  std::ostringstream out;
  if (const auto* s = node.as_string()) {
    out << '"' << s->get() << '"';
  } else if (const auto* i = node.as_integer()) {
    out << i->get();
  } else if (const auto* f = node.as_floating_point()) {
    const double v = f->get();
    if (std::isnan(v)) {
      out << "nan";
    } else if (std::isinf(v)) {
      out << (v > 0 ? "inf" : "-inf");
    } else {
      out << v;
    }
  } else if (const auto* b = node.as_boolean()) {
    out << (b->get() ? "true" : "false");
  } else if (const auto* a = node.as_array()) {
    out << '[';
    for (std::size_t k = 0; k < a->size(); ++k) {
      if (k > 0) out << ", ";
      out << value_text(*a->get(k));
    }
    out << ']';
  } else if (node.is_table()) {
    out << "{table}";
  } else {
    out << "(value)";
  }
  return out.str();
}

TableReader::TableReader(const toml::table& table, std::string file, std::string path)
    : table_(table), file_(std::move(file)), path_(std::move(path)) {}

std::string TableReader::key_path(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  if (key.empty()) return path_;
  return path_ + "." + std::string(key);
}

void TableReader::fail(std::string_view key, const toml::node* at, const std::string& reason) const {
  int line = 0;
  int column = 0;
  position_of(at != nullptr ? at : &table_, line, column);  // a missing key: its table
  throw ConfigError(file_, key_path(key), at != nullptr ? value_text(*at) : std::string(), reason,
                    line, column);
}

void TableReader::fail_table(const std::string& reason) const {
  int line = 0;
  int column = 0;
  position_of(&table_, line, column);
  throw ConfigError(file_, path_.empty() ? std::string("(top level)") : path_, "", reason, line,
                    column);
}

bool TableReader::has(std::string_view key) const {
  asked_.emplace(key);
  return table_.contains(key);
}

const toml::node* TableReader::node(std::string_view key) {
  asked_.emplace(key);
  const toml::node* n = table_.get(key);
  if (n != nullptr) used_.emplace(key);
  return n;
}

const toml::node& TableReader::required_node(std::string_view key) {
  const toml::node* n = node(key);
  if (n == nullptr) {
    // A typo shows up as a missing key: point at a present key that is close.
    std::string suggestion;
    for (auto&& [k, value] : table_) {
      if (asked_.count(k.str()) == 0 && edit_distance(k.str(), key) <= 2) suggestion = k.str();
    }
    fail(key, nullptr, "missing required key" + (suggestion.empty()
                                                     ? std::string()
                                                     : " (is '" + suggestion + "' a misspelling of it?)"));
  }
  return *n;
}

std::string TableReader::string(std::string_view key) {
  const toml::node& n = required_node(key);
  if (!n.is_string()) fail(key, &n, "must be a string");
  return n.as_string()->get();
}

std::optional<std::string> TableReader::optional_string(std::string_view key) {
  if (!has(key)) return std::nullopt;
  return string(key);
}

std::vector<std::string> TableReader::strings(std::string_view key) {
  const toml::node* n = node(key);
  if (n == nullptr) return {};
  const auto* a = n->as_array();
  if (a == nullptr) fail(key, n, "must be an array of strings");
  std::vector<std::string> out;
  for (const auto& e : *a) {
    if (!e.is_string()) fail(key, n, "must be an array of strings");
    out.push_back(e.as_string()->get());
  }
  return out;
}

std::string TableReader::choice(std::string_view key, const std::vector<std::string>& allowed) {
  const std::string value = string(key);
  for (const auto& a : allowed) {
    if (a == value) return value;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
  fail(key, table_.get(key), "must be one of " + list);
}

bool TableReader::boolean(std::string_view key, bool fallback) {
  const toml::node* n = node(key);
  if (n == nullptr) return fallback;
  if (!n->is_boolean()) fail(key, n, "must be true or false");
  return n->as_boolean()->get();
}

double TableReader::number_from(const toml::node& n, std::string_view key, bool infinity_allowed) const {
  double v = 0.0;
  if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = n.as_floating_point()) {
    v = f->get();
  } else {
    fail(key, &n, "must be a number");
  }
  if (const char* problem = number_problem(v, infinity_allowed)) fail(key, &n, problem);
  return v;
}

double TableReader::number(std::string_view key) { return number_from(required_node(key), key); }

std::optional<double> TableReader::optional_number(std::string_view key) {
  if (!has(key)) return std::nullopt;
  return number(key);
}

double TableReader::number_or_infinity(std::string_view key) {
  return number_from(required_node(key), key, true);
}

std::optional<double> TableReader::optional_number_or_infinity(std::string_view key) {
  if (!has(key)) return std::nullopt;
  return number_or_infinity(key);
}

std::uint64_t TableReader::unsigned_integer(std::string_view key, std::uint64_t fallback) {
  const toml::node* n = node(key);
  if (n == nullptr) return fallback;
  const auto* i = n->as_integer();
  if (i == nullptr || i->get() < 0) fail(key, n, "must be a non-negative integer");
  return static_cast<std::uint64_t>(i->get());
}

Eigen::VectorXd TableReader::vector_from(const toml::node& n, std::string_view key,
                                         Eigen::Index expected_size) {
  const auto* a = n.as_array();
  if (a == nullptr) fail(key, &n, "must be an array of numbers");
  const auto size = static_cast<Eigen::Index>(a->size());
  if (size == 0) fail(key, &n, "must not be empty");
  if (expected_size >= 0 && size != expected_size) {
    std::ostringstream s;
    s << "has " << size << " entries, expected " << expected_size;
    fail(key, &n, s.str());
  }
  Eigen::VectorXd out(size);
  for (Eigen::Index k = 0; k < size; ++k) {
    const toml::node& element = *a->get(static_cast<std::size_t>(k));
    if (!element.is_number()) fail(key, &n, "entry " + std::to_string(k) + " is not a number");
    out(k) = element.is_integer() ? static_cast<double>(element.as_integer()->get())
                                  : element.as_floating_point()->get();
    if (const char* problem = number_problem(out(k), false)) {
      fail(key, &n, "entry " + std::to_string(k) + " " + problem);
    }
  }
  return out;
}

Eigen::VectorXd TableReader::vector(std::string_view key, Eigen::Index expected_size) {
  return vector_from(required_node(key), key, expected_size);
}

std::optional<TableReader> TableReader::optional_table(std::string_view key) {
  const toml::node* n = node(key);
  if (n == nullptr) return std::nullopt;
  if (!n->is_table()) fail(key, n, "must be a table");
  return TableReader(*n->as_table(), file_, key_path(key));
}

TableReader TableReader::table(std::string_view key) {
  auto t = optional_table(key);
  if (!t) fail(key, nullptr, "missing required table [" + key_path(key) + "]");
  return *std::move(t);
}

std::vector<TableReader> TableReader::array_of_tables(std::string_view key, bool required) {
  std::vector<TableReader> out;
  const toml::node* n = node(key);
  if (n == nullptr) {
    if (required) fail(key, nullptr, "missing: at least one [[" + key_path(key) + "]] table is needed");
    return out;
  }
  const auto* a = n->as_array();
  if (a == nullptr || !a->is_array_of_tables()) fail(key, n, "must be an array of tables [[" + std::string(key) + "]]");
  for (std::size_t k = 0; k < a->size(); ++k) {
    out.emplace_back(*a->get(k)->as_table(), file_, key_path(key) + "[" + std::to_string(k) + "]");
  }
  return out;
}

void TableReader::finish() const {
  for (auto&& [key, value] : table_) {
    if (used_.count(key.str()) == 0) {
      std::string known;
      for (const auto& k : asked_) known += (known.empty() ? "" : ", ") + k;
      fail(key.str(), &value,
           "unknown key" + (known.empty() ? std::string() : " (known here: " + known + ")"));
    }
  }
}

void require_positive(TableReader& reader, std::string_view key, double value) {
  if (!(value > 0.0)) reader.fail(key, reader.raw().get(key), "must be > 0");
}

void require_non_negative(TableReader& reader, std::string_view key, double value) {
  if (!(value >= 0.0)) reader.fail(key, reader.raw().get(key), "must be >= 0");
}

void require_magnitude(TableReader& reader, std::string_view key, double value, const std::string& what) {
  if (std::isfinite(value) && std::abs(value) <= kMaxMagnitude) return;
  std::ostringstream s;
  s << what << " is " << value << ", beyond +-1e9 (a larger number is a mistake and could overflow the loop's arithmetic)";
  reader.fail(key, reader.raw().get(key), s.str());
}

}  // namespace mao::config::detail
