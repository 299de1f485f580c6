#pragma once
// Seconds (a double, as every option and file gives them) to an integer
// std::chrono duration without overflow: the value is bounded first, then
// rounded to the nearest tick (header-only, std only).
//
//   const auto timeout = cli::to_duration<std::chrono::milliseconds>(timeout_s, "--timeout");
//
// A number_option (number_option.hpp) is already bounded far below the
// largest representable duration (kMaxSeconds, 1e7 s, against about 9.2e9 s
// for nanoseconds in an int64); to_duration is the second check, where the
// conversion happens, and names what was converted.

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mao::cli {

// Throws std::invalid_argument "<what> <seconds> s: ..." when `seconds` is NaN,
// infinite, negative or too large for Duration's integer count.
template <class Duration>
Duration to_duration(double seconds, std::string_view what) {
  using Rep = typename Duration::rep;
  static_assert(std::numeric_limits<Rep>::is_integer, "to_duration: an integer duration");
  const double ticks_per_s = static_cast<double>(Duration::period::den) / static_cast<double>(Duration::period::num);
  // The largest count as a double that converts back without overflow
  // (Rep's max is not a double; the next double below it is safe).
  const double max_ticks = std::nextafter(static_cast<double>(std::numeric_limits<Rep>::max()), 0.0);
  const double ticks = seconds * ticks_per_s;
  if (!std::isfinite(seconds) || seconds < 0.0 || !(std::abs(ticks) <= max_ticks)) {
    std::ostringstream m;
    m << what << " " << seconds << " s: must be finite, >= 0 and at most " << max_ticks / ticks_per_s
      << " s to be counted in this clock's ticks";
    throw std::invalid_argument(m.str());
  }
  return Duration(static_cast<Rep>(std::llround(ticks)));
}

}  // namespace mao::cli
