#pragma once
// A CLI11 validator for numbers with a short message naming the value
// (CLI11's own range check prints DBL_MAX in full).

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

namespace mao::cli {

// Accepts a finite number > lower (>= lower with allow_equal).
inline CLI::Validator number_above(double lower, bool allow_equal) {
  CLI::Validator check(
      [lower, allow_equal](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool ok = end != text.c_str() && *end == '\0' && std::isfinite(v) &&
                        (allow_equal ? v >= lower : v > lower);
        if (ok) return {};
        std::ostringstream message;
        message << "'" << text << "' must be a number " << (allow_equal ? ">= " : "> ") << lower;
        return message.str();
      },
      "NUMBER");
  std::ostringstream description;
  description << "NUMBER" << (allow_equal ? ">=" : ">") << lower;
  check.description(description.str());
  return check;
}

}  // namespace mao::cli
