#include "cosmos/protocol.hpp"

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

namespace mao::cosmos {

namespace {

bool is_blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
bool is_alnum(char c) noexcept {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
bool is_digit(char c) noexcept { return c >= '0' && c <= '9'; }

// The whitespace-delimited token starting at pos (after skipping blanks).
std::string_view token_at(std::string_view s, std::size_t pos) {
  while (pos < s.size() && is_blank(s[pos])) ++pos;
  std::size_t end = pos;
  while (end < s.size() && !is_blank(s[end])) ++end;
  return s.substr(pos, end - pos);
}

// A complete decimal number (optional sign, digits, optional fraction and
// exponent); no "inf"/"nan", no hex, nothing left over.
std::optional<double> number_token(std::string_view t) {
  if (t.empty()) return std::nullopt;
  if (t.front() == '+') {
    t.remove_prefix(1);
    if (!t.empty() && t.front() == '-') return std::nullopt;
  }
  const std::string_view body = (!t.empty() && t.front() == '-') ? t.substr(1) : t;
  if (body.empty() || !(is_digit(body.front()) || (body.front() == '.' && body.size() > 1 && is_digit(body[1])))) {
    return std::nullopt;
  }
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v, std::chars_format::general);
  if (ec != std::errc{} || ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Every position where `key` starts at a word boundary (the byte before it,
// if any, is not a letter, digit or '_').
std::vector<std::size_t> find_word(std::string_view s, std::string_view key) {
  std::vector<std::size_t> at;
  for (std::size_t pos = s.find(key); pos != std::string_view::npos; pos = s.find(key, pos + 1)) {
    if (pos == 0 || !is_alnum(s[pos - 1])) at.push_back(pos);
  }
  return at;
}

std::string number_text(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

}  // namespace

char axis_letter(Axis axis) noexcept { return axis == Axis::kX ? 'x' : 'z'; }

double hard_travel_mm(Axis axis) noexcept { return axis == Axis::kX ? kHardTravelX_mm : kHardTravelZ_mm; }

double quantise_mm(double value_mm) noexcept { return std::round(value_mm * 1e4) / 1e4; }

ReplyError::ReplyError(std::string_view reply, std::string reason)
    : std::runtime_error("COSMOS reply \"" + quote_reply(reply) + "\": " + reason),
      quoted_(quote_reply(reply)),
      reason_(std::move(reason)) {}

std::string format_mm(double value_mm) {
  if (!std::isfinite(value_mm)) throw CommandError("offset " + number_text(value_mm) + " mm is not finite");
  if (std::abs(value_mm) >= 1e9) throw CommandError("offset " + number_text(value_mm) + " mm is not a plausible offset");
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value_mm, std::chars_format::fixed, 4);
  std::string text(buf.data(), r.ptr);
  if (text == "-0.0000") text = "0.0000";
  return text;
}

Command make_pushsub(Axis axis, double offset_mm) {
  const std::string text = format_mm(offset_mm);  // refuses NaN / inf
  const double sent = *number_token(text);
  const double limit = hard_travel_mm(axis);
  if (std::abs(sent) > limit) {
    throw CommandError(std::string("pushsub ") + axis_letter(axis) + " " + text + " refused: beyond the COSMOS hard limit |" +
                       static_cast<char>(axis_letter(axis) - 'a' + 'A') + "| <= " + number_text(limit) + " mm");
  }
  return Command{std::string("pushsub ") + axis_letter(axis) + " " + text + "\n", sent};
}

Command make_pullwte() { return Command{"pullwte\n", 0.0}; }

double parse_set_reply(std::string_view reply, Axis axis, double sent_mm, double tolerance_mm) {
  const char want = axis_letter(axis);
  std::vector<std::string_view> values;  // the token after each "set <want>"
  char other_seen = 0;
  for (const std::size_t pos : find_word(reply, "set")) {
    std::size_t p = pos + 3;
    if (p >= reply.size() || !is_blank(reply[p])) continue;  // "settle", "set:" ...
    while (p < reply.size() && is_blank(reply[p])) ++p;
    if (p >= reply.size()) continue;
    const char letter = reply[p];
    const bool word_end = p + 1 >= reply.size() || is_blank(reply[p + 1]);
    if (!word_end || (letter != 'x' && letter != 'z')) continue;  // "set up", "set xy"
    if (letter != want) {
      other_seen = letter;
      continue;
    }
    values.push_back(token_at(reply, p + 1));
  }
  const std::string field = std::string("\"set ") + want + " <value>\"";
  if (values.empty()) {
    if (other_seen != 0) {
      throw ReplyError(reply, std::string("expected ") + field + " but the reply is for axis " + other_seen);
    }
    throw ReplyError(reply, "no " + field + " in the reply");
  }
  if (values.size() > 1) throw ReplyError(reply, field + " occurs " + std::to_string(values.size()) + " times");
  if (values.front().empty()) throw ReplyError(reply, field + ": the value is missing");
  const auto value = number_token(values.front());
  if (!value) {
    throw ReplyError(reply, field + ": '" + quote_reply(values.front(), 32) + "' is not a finite decimal number");
  }
  if (!(std::abs(*value - sent_mm) <= tolerance_mm)) {
    throw ReplyError(reply, std::string("COSMOS set ") + want + " " + number_text(*value) + " mm but " +
                                number_text(sent_mm) + " mm was sent (tolerance " + number_text(tolerance_mm) + " mm)");
  }
  return *value;
}

namespace {

struct Field {
  std::string_view key;  // with its colon
  double min, max;
  const char* unit;
};

std::string_view weather_token(std::string_view reply, std::string_view key) {
  const auto at = find_word(reply, key);
  if (at.empty()) throw ReplyError(reply, "no \"" + std::string(key) + " <value>\" in the pullwte reply");
  if (at.size() > 1) {
    throw ReplyError(reply, "\"" + std::string(key) + "\" occurs " + std::to_string(at.size()) + " times");
  }
  const std::string_view t = token_at(reply, at.front() + key.size());
  if (t.empty()) throw ReplyError(reply, "\"" + std::string(key) + "\": the value is missing");
  return t;
}

double weather_number(std::string_view reply, const Field& f) {
  const std::string_view t = weather_token(reply, f.key);
  const auto v = number_token(t);
  if (!v) {
    throw ReplyError(reply, "\"" + std::string(f.key) + "\": '" + quote_reply(t, 32) + "' is not a finite decimal number");
  }
  if (*v < f.min || *v > f.max) {
    throw ReplyError(reply, "\"" + std::string(f.key) + "\" " + number_text(*v) + " " + f.unit + " is outside " +
                                number_text(f.min) + " .. " + number_text(f.max) + " " + f.unit);
  }
  return *v;
}

int two_digits(std::string_view t, std::size_t at) { return (t[at] - '0') * 10 + (t[at + 1] - '0'); }

}  // namespace

std::int64_t parse_jst_time(std::string_view text) {
  const auto fail = [&](const std::string& why) -> ReplyError {
    return ReplyError(text, "time (yymmddHHMMSS.ffffff, JST): " + why);
  };
  if (text.size() < 12) throw fail("fewer than 12 digits");
  for (std::size_t i = 0; i < 12; ++i) {
    if (!is_digit(text[i])) throw fail("character " + std::to_string(i + 1) + " is not a digit");
  }
  std::int64_t fraction_ns = 0;
  if (text.size() > 12) {
    if (text[12] != '.') throw fail("expected '.' after the 12 digits");
    const std::string_view frac = text.substr(13);
    if (frac.empty() || frac.size() > 9) throw fail("the fraction must have 1 to 9 digits");
    std::int64_t scale = 100'000'000;
    for (const char c : frac) {
      if (!is_digit(c)) throw fail("the fraction is not all digits");
      fraction_ns += (c - '0') * scale;
      scale /= 10;
    }
  }
  const int yy = two_digits(text, 0), mo = two_digits(text, 2), dd = two_digits(text, 4);
  const int hh = two_digits(text, 6), mi = two_digits(text, 8), ss = two_digits(text, 10);
  using namespace std::chrono;
  const year_month_day date{year{2000 + yy}, month{static_cast<unsigned>(mo)}, day{static_cast<unsigned>(dd)}};
  if (!date.ok()) throw fail("no such date 20" + std::string(text.substr(0, 2)) + "-" + std::string(text.substr(2, 2)) + "-" + std::string(text.substr(4, 2)));
  if (hh > 23 || mi > 59 || ss > 59) throw fail("no such time of day " + std::string(text.substr(6, 6)));
  const auto jst = sys_days{date} + hours{hh} + minutes{mi} + seconds{ss};
  const auto utc = jst - hours{9};  // JST = UTC + 9 h all year
  return duration_cast<nanoseconds>(utc.time_since_epoch()).count() + fraction_ns;
}

Weather parse_weather_reply(std::string_view reply) {
  Weather w;
  w.wind_m_per_s = weather_number(reply, {"wind:", 0.0, 100.0, "m/s"});
  w.temperature_c = weather_number(reply, {"tmp:", -60.0, 60.0, "deg C"});
  w.elevation_deg = weather_number(reply, {"el:", 0.0, 90.0, "deg"});
  const std::string_view t = weather_token(reply, "time:");
  try {
    w.time_utc_ns = parse_jst_time(t);
  } catch (const ReplyError& e) {
    throw ReplyError(reply, "\"time:\" '" + quote_reply(t, 32) + "': " + e.reason());
  }
  return w;
}

std::string quote_reply(std::string_view reply, std::size_t max_chars) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  const std::size_t n = std::min(reply.size(), max_chars);
  out.reserve(n + 16);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(reply[i]);
    switch (c) {
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      default:
        if (c >= 0x20 && c < 0x7f) {
          out += static_cast<char>(c);
        } else {
          out += "\\x";
          out += kHex[c >> 4];
          out += kHex[c & 0xf];
        }
    }
  }
  if (reply.size() > max_chars) out += "...(" + std::to_string(reply.size()) + " bytes)";
  return out;
}

}  // namespace mao::cosmos
