#pragma once
// The COSMOS text protocol of the Nobeyama 45 m antenna control system, as
// pure functions (standard library only): the commands mao sends, the
// parsers of COSMOS's replies, and the quoting used in every error.
//
// Wire format (one command per line, newline-terminated, ASCII):
//   pushsub x <mm>   ->  reply contains  "set x <mm>"
//   pushsub z <mm>   ->  reply contains  "set z <mm>"
//   pullwte          ->  reply contains  "wind: <m/s> tmp: <deg C> el: <deg> time: <yymmddHHMMSS.ffffff>"
// X and Z are offsets from the gravity-corrected cylinder positions (Z1 = Z2),
// in millimetres. The time is Japan Standard Time (UTC+9, no daylight saving).
//
// Number format sent: fixed point with exactly 4 decimals (0.1 um), '.' as
// the decimal point whatever the locale, a '-' for negative values and never
// "-0.0000"; e.g. "pushsub x -0.3750\n". NaN, infinities and values beyond
// the COSMOS hard limits (|X| <= 48 mm, |Z| <= 24 mm) are refused before any
// text exists (CommandError), so they can never reach the wire.
//
// "Contains" means: surrounding text is tolerated, but a reply is never
// guessed at. A reply parses only if the expected field occurs exactly once,
// at a word boundary, followed by one whitespace-delimited token that is a
// complete finite decimal number in range. Anything else is a ReplyError
// whose message quotes the reply (escaped, truncated) and says what was
// missing or wrong. Keys are matched case-sensitively, as COSMOS writes them.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mao::cosmos {

enum class Axis { kX, kZ };
char axis_letter(Axis axis) noexcept;  // 'x' or 'z', as on the wire

// COSMOS hard limits on the offsets, mm.
inline constexpr double kHardTravelX_mm = 48.0;
inline constexpr double kHardTravelZ_mm = 24.0;
double hard_travel_mm(Axis axis) noexcept;

// Resolution of the number format: 4 decimals of a millimetre.
inline constexpr double kResolution_mm = 1e-4;
// The value as it will be transmitted (rounded to 4 decimals).
double quantise_mm(double value_mm) noexcept;

// Default tolerance between the value sent and the value COSMOS confirms with
// "set": 1 um, which absorbs COSMOS echoing with 3 decimals (at most 0.5 um
// off) and is 50 x smaller than the smallest step the limits allow (0.05 mm).
inline constexpr double kDefaultSetTolerance_mm = 1e-3;

// A command that failed before being formatted (non-finite or out of limits).
class CommandError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A reply that does not parse. what() = "COSMOS reply \"<quoted>\": <reason>".
class ReplyError : public std::runtime_error {
 public:
  ReplyError(std::string_view reply, std::string reason);
  const std::string& quoted_reply() const noexcept { return quoted_; }  // as quote_reply() gives it
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string quoted_, reason_;
};

struct Command {
  std::string line;   // including the terminating '\n'
  double value_mm = 0.0;  // the value as transmitted (4 decimals); 0 for pullwte
};

// "pushsub x 1.2345\n". Throws CommandError for NaN, inf or |value| beyond the hard limit.
Command make_pushsub(Axis axis, double offset_mm);
// "pullwte\n".
Command make_pullwte();

// The number as the wire carries it: fixed, 4 decimals, no "-0.0000".
std::string format_mm(double value_mm);

// Parses a reply to `pushsub <axis> <sent_mm>` and returns the value COSMOS
// confirmed. Errors: no "set <axis>" (naming the other axis if that is what
// the reply holds), more than one, a missing or non-numeric or non-finite
// value, or |confirmed - sent_mm| > tolerance_mm.
double parse_set_reply(std::string_view reply, Axis axis, double sent_mm,
                       double tolerance_mm = kDefaultSetTolerance_mm);

struct Weather {
  double wind_m_per_s = 0.0;       // wind speed, m/s, 0 .. 100
  double temperature_c = 0.0;  // air temperature, deg C, -60 .. 60
  double elevation_deg = 0.0;  // antenna elevation, deg, 0 .. 90
  std::int64_t time_utc_ns = 0;  // COSMOS's time stamp, ns since 1970-01-01 UTC (converted from JST)
};

// Parses a pullwte reply. Each of "wind:", "tmp:", "el:", "time:" must occur
// exactly once, followed (after optional blanks) by its value.
Weather parse_weather_reply(std::string_view reply);

// "yymmddHHMMSS" optionally followed by '.' and 1..9 fraction digits, JST
// (years 2000..2099; seconds 0..59, no leap second) -> ns since the Unix epoch, UTC.
// Throws ReplyError quoting `text`.
std::int64_t parse_jst_time(std::string_view text);

// The reply for messages: at most max_chars input bytes, '"', '\\' and every
// byte outside printable ASCII escaped (\n, \r, \t, \xNN), then
// "...(N bytes)" if truncated.
std::string quote_reply(std::string_view reply, std::size_t max_chars = 120);

}  // namespace mao::cosmos
