// libFuzzer target for every COSMOS reply parser (mao_cosmos). Not built by
// CMake; build and run with
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I common \
//       tests/fuzz/cosmos_reply_fuzz.cpp common/cosmos/*.cpp -o /tmp/cosmos_fuzz
//   /tmp/cosmos_fuzz -max_total_time=60
// Each parser either returns a value that satisfies its contract or throws
// ReplyError with a bounded, printable message; anything else (a crash, a
// sanitizer report, another exception, a contract breach) aborts.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "cosmos/protocol.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void check_message(const mao::cosmos::ReplyError& e) {
  // Quoted at most 120 input bytes (4 output chars each) plus the reason.
  const std::string_view what = e.what();
  check(what.size() < 1200);
  for (const char c : e.quoted_reply()) check(c >= 0x20 && c < 0x7f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mao::cosmos;
  const std::string_view reply(reinterpret_cast<const char*>(data), size);
  // The first byte picks the value "sent", so the tolerance check is reached too.
  const double sent = size > 0 ? (static_cast<int>(data[0]) - 128) / 8.0 : 0.0;
  for (const Axis axis : {Axis::kX, Axis::kZ}) {
    try {
      const double v = parse_set_reply(reply, axis, sent);
      check(std::isfinite(v) && std::abs(v - sent) <= kDefaultSetTolerance_mm);
    } catch (const ReplyError& e) {
      check_message(e);
    }
  }
  try {
    const Weather w = parse_weather_reply(reply);
    check(w.wind_m_per_s >= 0.0 && w.wind_m_per_s <= 100.0);
    check(w.temperature_c >= -60.0 && w.temperature_c <= 60.0);
    check(w.elevation_deg >= 0.0 && w.elevation_deg <= 90.0);
    // 2000-01-01 00:00 JST .. 2100-01-01 00:00 JST, in UTC ns.
    check(w.time_utc_ns >= 946'652'400LL * 1'000'000'000 && w.time_utc_ns < 4'102'412'400LL * 1'000'000'000);
  } catch (const ReplyError& e) {
    check_message(e);
  }
  try {
    (void)parse_jst_time(reply);
  } catch (const ReplyError& e) {
    check_message(e);
  }
  check(quote_reply(reply).size() <= 120 * 4 + 32);
  return 0;
}
