#pragma once
// UTC calendar arithmetic for VDIF time stamps, on int64 nanoseconds since
// 1970-01-01T00:00:00 UTC (POSIX time: leap seconds are not counted, as in
// VDIF's "seconds since the reference epoch"). No timezone database.
//
// VDIF reference epoch k (6 bits, 0..63) starts at 2000-01-01 + 6k months,
// 00:00 UTC: k = 0 -> 2000-01-01, k = 1 -> 2000-07-01, k = 48 -> 2024-01-01.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace mao::correlator {

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;
inline constexpr std::int64_t kNsPerDay = 86'400 * kNsPerSecond;

// Days from 1970-01-01 to the given proleptic Gregorian date (negative before).
// month 1..12, day 1..31 (not validated against the month length).
std::int64_t days_from_civil(std::int64_t year, int month, int day) noexcept;

struct CivilDate {
  std::int64_t year;
  int month;  // 1..12
  int day;    // 1..31
};
// Inverse of days_from_civil.
CivilDate civil_from_days(std::int64_t days) noexcept;

// Start of VDIF reference epoch k, UTC ns.
std::int64_t epoch_start_ns(int epoch) noexcept;

// The reference epoch that contains t (the largest k with epoch_start_ns(k) <= t);
// may be outside 0..63 - the caller checks.
int epoch_containing(std::int64_t t_ns) noexcept;

// Floor division and modulo for negative numerators (denominator > 0).
constexpr std::int64_t floor_div(std::int64_t a, std::int64_t b) noexcept {
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}
constexpr std::int64_t floor_mod(std::int64_t a, std::int64_t b) noexcept { return a - floor_div(a, b) * b; }

// A UTC instant as text: integer nanoseconds since 1970 ("1765612800000000000"),
// or ISO 8601 "YYYY-MM-DDTHH:MM:SS[.fraction][Z]" (a space may replace the T;
// no zone other than Z/UTC; fractions to 1 ns). nullopt if it is neither or a
// field is out of range.
std::optional<std::int64_t> parse_utc_ns(std::string_view text) noexcept;

// t as ISO 8601 UTC to the millisecond, "2026-12-13T11:12:00.250Z" (what
// parse_utc_ns reads back, to the millisecond).
std::string format_utc_ms(std::int64_t t_ns);

}  // namespace mao::correlator
