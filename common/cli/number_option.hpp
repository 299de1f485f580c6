#pragma once
// The one mechanism by which every number on a mao command line (and in a
// service's --config file, which CLI11 reads into the same options) is
// bounded and checked (header-only). Each numeric option declares its unit,
// its closed range [min, max], and whether an explicit 0 is accepted and what
// it means:
//
//   cli::number_option(app, "--duration", duration_s, "stop after this many seconds",
//                      {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s", .zero = "until SIGINT"});
//   cli::number_option(app, "--realtime-priority", o.realtime_priority, "SCHED_FIFO priority",
//                      {.min = 1, .max = 99, .zero = "normal scheduling"})->capture_default_str();
//
// - The value must be a finite number (NaN, inf, text refused), an integer
//   for an integer target (int, unsigned, std::uint16_t, ..., std::optional
//   of them), and within [min, max]; or exactly 0 where `zero` says what 0
//   means. A 0 inside [min, max] is an ordinary value (say so in `zero` if it
//   is special). Anything else is refused at parse time, so the program exits
//   2 (cli::parse_or_exit) with
//     <program>: --duration: 1e10 is out of range: allowed 0.001 .. 1e7 s, or 0 (until SIGINT)
//   and, from a --config file,
//     <program>: <file>:<line>: duration = 1e10: out of range: allowed ... (parse.hpp).
// - --help shows the range after the description, in one form that
//   tests/unit/number_options_test.cpp reads back from every program:
//     [0.001 .. 1e7 s; 0: until SIGINT]      [1 .. 99; 0: normal scheduling]
// - A default value is not checked (CLI11 validates only what was given):
//   leave a sentinel default such as "0: the profile's" out of the range,
//   and 0 given explicitly is then refused by name ("0 is not a default").
// - Seconds become an integer std::chrono duration only through
//   cli::to_duration (seconds.hpp), after the option has bounded them.
//
// Bounds shared by many options are named below; pick a range that is far
// wider than any real use and far narrower than overflow.

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "cli/seconds.hpp"

namespace mao::cli {

// Longest run, recording, wait or delay, s (about 116 days): in nanoseconds
// it fits an int64 1000 times over.
inline constexpr double kMaxSeconds = 1e7;
// Longest timeout or period of a watchdog, heartbeat or report, s.
inline constexpr double kMaxPeriodSeconds = 3600.0;
// Highest rate of a loop, drive or publication, Hz (a period of 10 us).
inline constexpr double kMaxRateHz = 1e5;
// A DDS domain id (Cyclone's limit for the default port mapping).
inline constexpr double kMaxDomainId = 230;
// A noise seed: any integer a double holds exactly and well below 2^53.
inline constexpr double kMaxSeed = 1e15;

// What a numeric option accepts (see the header comment).
struct Range {
  double min = 0.0;
  double max = 0.0;
  std::string_view unit = {};  // "s", "Hz", "m", "ms", "deg", ...; empty: a count or a ratio
  std::string_view zero = {};  // what an explicit 0 means; empty: 0 only if min <= 0 <= max
};

namespace detail {

template <class T>
struct Unwrapped {
  using type = T;
};
template <class T>
struct Unwrapped<std::optional<T>> {
  using type = T;
};

// A bound as written in the help and in messages: 3600, 0.001, 1e7, -1.
inline std::string bound_text(double v) {
  char buffer[40];
  if (v == std::floor(v) && std::abs(v) < 1e6) {
    std::snprintf(buffer, sizeof buffer, "%.0f", v);
    return buffer;
  }
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  std::string s = buffer;
  // 1e+07 -> 1e7, 1e-05 -> 1e-5
  const auto e = s.find('e');
  if (e != std::string::npos) {
    std::string mantissa = s.substr(0, e), exponent = s.substr(e + 1);
    const bool negative = exponent[0] == '-';
    exponent.erase(0, (exponent[0] == '+' || exponent[0] == '-') ? 1 : 0);
    exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
    s = mantissa + "e" + (negative ? "-" : "") + exponent;
  }
  return s;
}

// "0.001 .. 1e7 s; 0: until SIGINT", the range as --help shows it (in [ ]).
inline std::string range_text(const Range& r) {
  std::string s = bound_text(r.min) + " .. " + bound_text(r.max);
  if (!r.unit.empty()) s += " " + std::string(r.unit);
  if (!r.zero.empty()) s += "; 0: " + std::string(r.zero);
  return s;
}

// "allowed 0.001 .. 1e7 s, or 0 (until SIGINT)", for messages.
inline std::string allowed_text(const Range& r, bool integer) {
  std::string s = std::string("allowed ") + (integer ? "an integer " : "") + bound_text(r.min) + " .. " +
                  bound_text(r.max);
  if (!r.unit.empty()) s += " " + std::string(r.unit);
  if (!r.zero.empty() && !(r.min <= 0.0 && 0.0 <= r.max)) s += ", or 0 (" + std::string(r.zero) + ")";
  return s;
}

// Why `text` is refused ("" when it is accepted).
inline std::string refusal(const std::string& text, const Range& r, bool integer, bool is_unsigned) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  double v = 0.0;
  bool parsed = false;
  if (integer) {
    // Integers are read as integers (no "1e3", no "2.5"); a minus sign on an
    // unsigned target is refused here, not wrapped round by strtoull.
    if (is_unsigned && text.find('-') != std::string::npos) {
      parsed = false;
    } else if (is_unsigned) {
      const unsigned long long u = std::strtoull(begin, &end, 10);
      parsed = end != begin && *end == '\0' && errno != ERANGE;
      v = static_cast<double>(u);
    } else {
      const long long i = std::strtoll(begin, &end, 10);
      parsed = end != begin && *end == '\0' && errno != ERANGE;
      v = static_cast<double>(i);
    }
  } else {
    v = std::strtod(begin, &end);
    parsed = end != begin && *end == '\0';
  }
  const std::string allowed = allowed_text(r, integer);
  if (!parsed) return text + (integer ? " is not an integer: " : " is not a number: ") + allowed;
  if (!std::isfinite(v)) return text + " is not a finite number: " + allowed;
  if (v == 0.0 && !r.zero.empty()) return {};
  if (!(r.min <= v && v <= r.max)) return text + " is out of range: " + allowed;
  return {};
}

}  // namespace detail

// The validator alone, for an option CLI11 already made (e.g. a vector's
// elements with ->each); `integer` / `is_unsigned` say how text is read.
inline CLI::Validator number_in(const Range& range, bool integer = false, bool is_unsigned = false) {
  if (!std::isfinite(range.min) || !std::isfinite(range.max) || !(range.min <= range.max)) {
    throw std::logic_error("cli::number_in: the range must be finite with min <= max");
  }
  return CLI::Validator(
      [range, integer, is_unsigned](std::string& text) { return detail::refusal(text, range, integer, is_unsigned); },
      "", "number_in");
}

// Adds the option `name` on `app` (or an option group) for `target`, with
// `help` followed by " [<range>]", checked by number_in. Returns the option
// for CLI11's chain (->capture_default_str(), ->required(), ...).
template <class T>
CLI::Option* number_option(CLI::App& app, const std::string& name, T& target, const std::string& help,
                           const Range& range) {
  using Value = typename detail::Unwrapped<T>::type;
  static_assert(std::is_arithmetic_v<Value> && !std::is_same_v<Value, bool>, "number_option: a number");
  constexpr bool integer = std::is_integral_v<Value>;
  constexpr bool is_unsigned = std::is_unsigned_v<Value>;
  if constexpr (integer) {  // a range the target cannot hold would let a value wrap round
    if (range.min < static_cast<double>(std::numeric_limits<Value>::lowest()) ||
        range.max > static_cast<double>(std::numeric_limits<Value>::max())) {
      throw std::logic_error("cli::number_option " + name + ": the range exceeds the target's type");
    }
  }
  return app.add_option(name, target, help + " [" + detail::range_text(range) + "]")
      ->check(number_in(range, integer, is_unsigned));
}

}  // namespace mao::cli
