#include "correlator/utc_time.hpp"

#include <cstdio>

namespace mao::correlator {

// Count days in a calendar whose year starts on 1 March, so the leap day is
// the last day of the year; then shift the origin to 1970-01-01.
std::int64_t days_from_civil(std::int64_t year, int month, int day) noexcept {
  const std::int64_t y = month <= 2 ? year - 1 : year;      // March-based year
  const std::int64_t m = month <= 2 ? month + 9 : month - 3; // 0 = March .. 11 = February
  const std::int64_t cycle = floor_div(y, 400);              // 400-year cycles of 146097 days
  const std::int64_t year_of_cycle = y - cycle * 400;        // 0..399
  // Days before month m in a March-based year: 31,30,31,30,31,31,30,31,30,31,31 -> (153 m + 2) / 5.
  const std::int64_t day_of_year = (153 * m + 2) / 5 + (day - 1);
  const std::int64_t day_of_cycle =
      year_of_cycle * 365 + year_of_cycle / 4 - year_of_cycle / 100 + day_of_year;
  // 0000-03-01 is day -719468 relative to 1970-01-01.
  return cycle * 146097 + day_of_cycle - 719468;
}

CivilDate civil_from_days(std::int64_t days) noexcept {
  const std::int64_t z = days + 719468;  // days since 0000-03-01
  const std::int64_t cycle = floor_div(z, 146097);
  const std::int64_t day_of_cycle = z - cycle * 146097;  // 0..146096
  // Years of the cycle: remove the leap days (one every 4 years, none every 100, one every 400).
  const std::int64_t year_of_cycle =
      (day_of_cycle - day_of_cycle / 1460 + day_of_cycle / 36524 - day_of_cycle / 146096) / 365;
  const std::int64_t day_of_year =
      day_of_cycle - (365 * year_of_cycle + year_of_cycle / 4 - year_of_cycle / 100);
  const std::int64_t m = (5 * day_of_year + 2) / 153;  // 0 = March
  const int day = static_cast<int>(day_of_year - (153 * m + 2) / 5 + 1);
  const int month = static_cast<int>(m < 10 ? m + 3 : m - 9);
  const std::int64_t year = year_of_cycle + cycle * 400 + (month <= 2 ? 1 : 0);
  return {year, month, day};
}

std::int64_t epoch_start_ns(int epoch) noexcept {
  const std::int64_t year = 2000 + floor_div(epoch, 2);
  const int month = floor_mod(epoch, 2) == 0 ? 1 : 7;
  return days_from_civil(year, month, 1) * kNsPerDay;
}

int epoch_containing(std::int64_t t_ns) noexcept {
  const CivilDate d = civil_from_days(floor_div(t_ns, kNsPerDay));
  return static_cast<int>((d.year - 2000) * 2 + (d.month >= 7 ? 1 : 0));
}

namespace {

// Reads exactly `digits` decimal digits at text[pos]; advances pos.
bool read_digits(std::string_view text, std::size_t& pos, int digits, std::int64_t& value) noexcept {
  value = 0;
  for (int i = 0; i < digits; ++i, ++pos) {
    if (pos >= text.size() || text[pos] < '0' || text[pos] > '9') return false;
    value = value * 10 + (text[pos] - '0');
  }
  return true;
}

}  // namespace

std::optional<std::int64_t> parse_utc_ns(std::string_view text) noexcept {
  if (text.empty()) return std::nullopt;
  // Integer nanoseconds (optionally negative).
  {
    std::size_t i = (text[0] == '-') ? 1 : 0;
    bool all_digits = i < text.size();
    for (std::size_t j = i; j < text.size(); ++j) all_digits = all_digits && text[j] >= '0' && text[j] <= '9';
    if (all_digits) {
      if (text.size() - i > 19) return std::nullopt;  // beyond int64
      std::int64_t v = 0;
      for (std::size_t j = i; j < text.size(); ++j) {
        const int d = text[j] - '0';
        if (v > (INT64_MAX - d) / 10) return std::nullopt;
        v = v * 10 + d;
      }
      return i == 1 ? -v : v;
    }
  }
  std::size_t pos = 0;
  std::int64_t year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!read_digits(text, pos, 4, year) || pos >= text.size() || text[pos++] != '-') return std::nullopt;
  if (!read_digits(text, pos, 2, month) || pos >= text.size() || text[pos++] != '-') return std::nullopt;
  if (!read_digits(text, pos, 2, day) || pos >= text.size() || (text[pos] != 'T' && text[pos] != ' ')) return std::nullopt;
  ++pos;
  if (!read_digits(text, pos, 2, hour) || pos >= text.size() || text[pos++] != ':') return std::nullopt;
  if (!read_digits(text, pos, 2, minute) || pos >= text.size() || text[pos++] != ':') return std::nullopt;
  if (!read_digits(text, pos, 2, second)) return std::nullopt;
  std::int64_t fraction_ns = 0;
  if (pos < text.size() && text[pos] == '.') {
    ++pos;
    int digits = 0;
    std::int64_t scale = 100'000'000;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
      if (digits >= 9) return std::nullopt;
      fraction_ns += (text[pos] - '0') * scale;
      scale /= 10;
      ++digits;
      ++pos;
    }
    if (digits == 0) return std::nullopt;
  }
  if (pos < text.size() && text[pos] == 'Z') ++pos;
  if (pos != text.size()) return std::nullopt;
  static constexpr int kDaysIn[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (month < 1 || month > 12 || day < 1 || day > kDaysIn[month - 1] || hour > 23 || minute > 59 || second > 59) {
    return std::nullopt;
  }
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  if (month == 2 && day == 29 && !leap) return std::nullopt;
  const std::int64_t days = days_from_civil(year, static_cast<int>(month), static_cast<int>(day));
  return days * kNsPerDay + ((hour * 60 + minute) * 60 + second) * kNsPerSecond + fraction_ns;
}

std::string format_utc_ms(std::int64_t t_ns) {
  const std::int64_t ms = floor_div(t_ns, 1'000'000);
  const std::int64_t days = floor_div(ms, 86'400'000);
  const std::int64_t in_day = ms - days * 86'400'000;
  const CivilDate d = civil_from_days(days);
  char text[40];
  std::snprintf(text, sizeof text, "%04lld-%02d-%02dT%02lld:%02lld:%02lld.%03lldZ", static_cast<long long>(d.year), d.month,
                d.day, static_cast<long long>(in_day / 3'600'000), static_cast<long long>(in_day / 60'000 % 60),
                static_cast<long long>(in_day / 1000 % 60), static_cast<long long>(in_day % 1000));
  return text;
}

}  // namespace mao::correlator
