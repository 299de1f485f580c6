#include "named_values.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace mao::maoctl {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::vector<NamedValue> parse_named(const std::string& option, const std::vector<std::string>& tokens,
                                    const std::string& example) {
  std::vector<NamedValue> out;
  const std::string form = "give NAME=VALUE for each, e.g. " + option + " " + example;
  for (const auto& token : tokens) {
    const std::size_t eq = token.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw std::invalid_argument(option + ": \"" + token + "\" has no name: values are never taken by position; " +
                                  form);
    }
    NamedValue v{token.substr(0, eq), 0.0};
    const std::string number = token.substr(eq + 1);
    char* end = nullptr;
    errno = 0;
    v.value = number.empty() ? 0.0 : std::strtod(number.c_str(), &end);
    if (number.empty() || end != number.c_str() + number.size()) {
      throw std::invalid_argument(option + ": \"" + token + "\": \"" + number + "\" is not a number; " + form);
    }
    if (!std::isfinite(v.value) || errno == ERANGE) {
      throw std::invalid_argument(option + ": \"" + token + "\": the value must be finite");
    }
    for (const auto& seen : out) {
      if (seen.name == v.name) throw std::invalid_argument(option + ": " + v.name + " is given twice");
    }
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument(option + ": no values; " + form);
  return out;
}

std::vector<double> in_order(const std::string& option, const std::vector<NamedValue>& given,
                             const std::vector<std::string>& names, const std::string& what,
                             const std::string& whose) {
  const std::string plural = what == "axis" ? "axes" : what + "s";
  const std::string known = whose + "'s " + (names.size() == 1 ? what + " is " : plural + " are ") + joined(names);
  for (const auto& g : given) {
    bool found = false;
    for (const auto& n : names) found = found || n == g.name;
    if (!found) throw std::invalid_argument(option + ": unknown " + what + " \"" + g.name + "\": " + known);
  }
  std::vector<double> values;
  std::vector<std::string> missing;
  for (const auto& n : names) {
    bool found = false;
    for (const auto& g : given) {
      if (g.name == n) {
        values.push_back(g.value);
        found = true;
      }
    }
    if (!found) missing.push_back(n);
  }
  if (!missing.empty()) {
    throw std::invalid_argument(option + ": " + what + " " + joined(missing) + " missing: " + known +
                                "; give each once");
  }
  return values;
}

}  // namespace mao::maoctl
