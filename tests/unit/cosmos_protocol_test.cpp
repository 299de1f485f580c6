// The COSMOS protocol library: command formatting, each reply parser, the JST
// time conversion and the limits. Every expected value is worked out by hand
// in the comment next to it; doubles compare exactly where the value is a
// parse of a short decimal (the same text gives the same double), otherwise
// within the stated tolerance.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "cosmos/limits.hpp"
#include "cosmos/protocol.hpp"

namespace mao::cosmos {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kNsPerS = 1'000'000'000;

// The error message of `f`, or "" if it did not throw E.
template <class E, class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

// ---- formatting ----

TEST(CosmosFormat, FixedFourDecimalsNewlineTerminated) {
  EXPECT_EQ(make_pushsub(Axis::kX, 1.23456).line, "pushsub x 1.2346\n");  // rounds half up at the 5th decimal
  EXPECT_DOUBLE_EQ(make_pushsub(Axis::kX, 1.23456).value_mm, 1.2346);
  EXPECT_EQ(make_pushsub(Axis::kX, -0.375).line, "pushsub x -0.3750\n");
  EXPECT_EQ(make_pushsub(Axis::kZ, 0.0).line, "pushsub z 0.0000\n");
  EXPECT_EQ(make_pushsub(Axis::kZ, -0.00001).line, "pushsub z 0.0000\n");  // never "-0.0000"
  EXPECT_EQ(make_pushsub(Axis::kZ, 12.0).line, "pushsub z 12.0000\n");
  EXPECT_EQ(make_pullwte().line, "pullwte\n");
}

TEST(CosmosFormat, RefusesNonFiniteAndBeyondHardLimits) {
  EXPECT_NE(error_of<CommandError>([] { make_pushsub(Axis::kX, kNaN); }).find("not finite"), std::string::npos);
  EXPECT_NE(error_of<CommandError>([] { make_pushsub(Axis::kZ, kInf); }).find("not finite"), std::string::npos);
  EXPECT_NE(error_of<CommandError>([] { make_pushsub(Axis::kZ, -kInf); }).find("not finite"), std::string::npos);
  // The limits hold for the value as transmitted: 24.00004 is sent as 24.0000.
  EXPECT_EQ(make_pushsub(Axis::kZ, 24.0).line, "pushsub z 24.0000\n");
  EXPECT_EQ(make_pushsub(Axis::kZ, 24.00004).line, "pushsub z 24.0000\n");
  EXPECT_EQ(make_pushsub(Axis::kX, -48.0).line, "pushsub x -48.0000\n");
  const std::string z = error_of<CommandError>([] { make_pushsub(Axis::kZ, 24.0001); });
  EXPECT_NE(z.find("|Z| <= 24 mm"), std::string::npos) << z;
  const std::string x = error_of<CommandError>([] { make_pushsub(Axis::kX, -48.0001); });
  EXPECT_NE(x.find("|X| <= 48 mm"), std::string::npos) << x;
  EXPECT_FALSE(error_of<CommandError>([] { make_pushsub(Axis::kX, 1e300); }).empty());
}

// ---- set replies ----

TEST(CosmosSetReply, PlainAndWithSurroundingText) {
  EXPECT_EQ(parse_set_reply("set x 1.2346", Axis::kX, 1.2346), 1.2346);
  EXPECT_EQ(parse_set_reply("set z -0.3000\r", Axis::kZ, -0.3), -0.3);
  EXPECT_EQ(parse_set_reply("OK pushsub done: set x 1.2346 (cylinders moving)", Axis::kX, 1.2346), 1.2346);
  EXPECT_EQ(parse_set_reply("set  x\t+0.5 ", Axis::kX, 0.5), 0.5);
}

TEST(CosmosSetReply, WithinToleranceOfWhatWasSent) {
  // COSMOS echoing 3 decimals: |1.235 - 1.2346| = 0.0004 <= 0.001 (default).
  EXPECT_EQ(parse_set_reply("set x 1.235", Axis::kX, 1.2346), 1.235);
  // |1.3 - 1.2346| = 0.0654 > 0.001.
  const std::string e = error_of<ReplyError>([] { parse_set_reply("set x 1.3", Axis::kX, 1.2346); });
  EXPECT_NE(e.find("COSMOS set x 1.3 mm but 1.2346 mm was sent"), std::string::npos) << e;
  // A tighter tolerance: 0.0004 > 0.0001.
  EXPECT_FALSE(error_of<ReplyError>([] { parse_set_reply("set x 1.235", Axis::kX, 1.2346, 1e-4); }).empty());
}

TEST(CosmosSetReply, MissingWrongAxisGarbageNeverGuessed) {
  const auto err = [](std::string reply, Axis axis = Axis::kX) {
    return error_of<ReplyError>([&] { parse_set_reply(reply, axis, 1.0); });
  };
  EXPECT_NE(err("ok").find("no \"set x <value>\" in the reply"), std::string::npos);
  EXPECT_NE(err("").find("no \"set x <value>\""), std::string::npos);
  EXPECT_NE(err("set z 1.0").find("the reply is for axis z"), std::string::npos);
  EXPECT_NE(err("set x 1.0", Axis::kZ).find("the reply is for axis x"), std::string::npos);
  EXPECT_NE(err("set x ").find("the value is missing"), std::string::npos);
  EXPECT_NE(err("set x abc").find("'abc' is not a finite decimal number"), std::string::npos);
  EXPECT_NE(err("set x nan").find("'nan' is not a finite"), std::string::npos);
  EXPECT_NE(err("set x inf").find("is not a finite"), std::string::npos);
  EXPECT_NE(err("set x 1.0mm").find("'1.0mm' is not a finite"), std::string::npos);
  EXPECT_NE(err("set x 0x1p0").find("is not a finite"), std::string::npos);
  EXPECT_NE(err("set x +-1").find("is not a finite"), std::string::npos);
  EXPECT_NE(err("set x 1e999").find("is not a finite"), std::string::npos);  // overflows
  EXPECT_NE(err("set x 1.0 set x 1.0").find("occurs 2 times"), std::string::npos);
  EXPECT_NE(err("reset x 1.0").find("no \"set x"), std::string::npos);   // not a word "set"
  EXPECT_NE(err("settle x 1.0").find("no \"set x"), std::string::npos);
  EXPECT_NE(err("set xy 1.0").find("no \"set x"), std::string::npos);
}

TEST(CosmosSetReply, ErrorQuotesTheReplyEscapedAndTruncated) {
  const std::string e = error_of<ReplyError>([] { parse_set_reply(std::string("bad\x01\"\\\n", 7), Axis::kX, 1.0); });
  EXPECT_EQ(e.rfind("COSMOS reply \"bad\\x01\\\"\\\\\\n\": ", 0), 0u) << e;
  const std::string long_reply(500, 'q');
  const std::string t = error_of<ReplyError>([&] { parse_set_reply(long_reply, Axis::kX, 1.0); });
  EXPECT_NE(t.find(std::string(120, 'q') + "...(500 bytes)\""), std::string::npos);
  EXPECT_EQ(t.find(std::string(121, 'q')), std::string::npos);
  EXPECT_EQ(quote_reply("\xff\t"), "\\xff\\t");
}

// ---- pullwte ----

// 2024-01-01T00:00:00Z = 1704067200 s: 54 years since 1970 with 13 leap days
// (1972 .. 2020): (54 x 365 + 13) x 86400 = 19723 x 86400.
constexpr std::int64_t k2024_s = 19723LL * 86400;

TEST(CosmosWeatherReply, GoodReplyAndJstToUtc) {
  static_assert(k2024_s == 1704067200);
  const Weather w = parse_weather_reply("wind: 3.5 tmp: -2.25 el: 45.5 time: 240101083000.500000");
  EXPECT_EQ(w.wind_m_per_s, 3.5);
  EXPECT_EQ(w.temperature_c, -2.25);
  EXPECT_EQ(w.elevation_deg, 45.5);
  // 2024-01-01 08:30:00.5 JST = 2023-12-31 23:30:00.5 UTC: crosses midnight and the new year.
  EXPECT_EQ(w.time_utc_ns, (k2024_s - 1800) * kNsPerS + 500'000'000);
}

TEST(CosmosWeatherReply, SurroundingTextAnyOrder) {
  const Weather w =
      parse_weather_reply("pullwte ok\r\nel:30 wind:0 time: 240101090000.000000 tmp: 12 (station 1)\r");
  EXPECT_EQ(w.elevation_deg, 30.0);
  EXPECT_EQ(w.wind_m_per_s, 0.0);
  EXPECT_EQ(w.temperature_c, 12.0);
  EXPECT_EQ(w.time_utc_ns, k2024_s * kNsPerS);  // 09:00 JST = 00:00 UTC
}

TEST(CosmosJstTime, HandComputedInstants) {
  // 2025-01-01 00:00 JST = 2024-12-31 15:00 UTC; 2024 has 366 days.
  EXPECT_EQ(parse_jst_time("250101000000.000000"), (k2024_s + 366 * 86400 - 9 * 3600) * kNsPerS);
  // 2024-06-15 08:00 JST = 2024-06-14 23:00 UTC; 2024-06-15 is day 31+29+31+30+31+14 = 166 after 01-01.
  EXPECT_EQ(parse_jst_time("240615080000"), (k2024_s + 166 * 86400 - 3600) * kNsPerS);
  // 2024-03-01 05:00:00.000001 JST = 2024-02-29 20:00:00.000001 UTC (leap day); 03-01 is day 60.
  EXPECT_EQ(parse_jst_time("240301050000.000001"), (k2024_s + 60 * 86400 - 4 * 3600) * kNsPerS + 1000);
  // Fraction digits are a decimal fraction: .5 = .500000; 9 digits reach 1 ns.
  EXPECT_EQ(parse_jst_time("240101090000.5"), k2024_s * kNsPerS + 500'000'000);
  EXPECT_EQ(parse_jst_time("240101090000.000000007"), k2024_s * kNsPerS + 7);
  // 2000-01-01 09:00 JST = 946684800 s (30 years, 7 leap days: 10957 days).
  EXPECT_EQ(parse_jst_time("000101090000"), 10957LL * 86400 * kNsPerS);
}

TEST(CosmosJstTime, BadTimes) {
  const auto err = [](const char* t) { return error_of<ReplyError>([&] { parse_jst_time(t); }); };
  EXPECT_NE(err("230229000000").find("no such date 2023-02-29"), std::string::npos);  // 2023 is not a leap year
  EXPECT_NE(err("241301000000").find("no such date"), std::string::npos);
  EXPECT_NE(err("240100000000").find("no such date"), std::string::npos);
  EXPECT_NE(err("240101240000").find("no such time of day 240000"), std::string::npos);
  EXPECT_NE(err("240101236000").find("no such time of day"), std::string::npos);
  EXPECT_NE(err("240101235960").find("no such time of day"), std::string::npos);  // no leap second
  EXPECT_NE(err("24010108300").find("fewer than 12 digits"), std::string::npos);
  EXPECT_NE(err("2401010830a0").find("character 11 is not a digit"), std::string::npos);
  EXPECT_NE(err("240101083000.").find("1 to 9 digits"), std::string::npos);
  EXPECT_NE(err("240101083000.1234567890").find("1 to 9 digits"), std::string::npos);
  EXPECT_NE(err("240101083000.5x").find("not all digits"), std::string::npos);
  EXPECT_NE(err("240101083000,5").find("expected '.'"), std::string::npos);
}

TEST(CosmosWeatherReply, MissingDuplicatedGarbageAndOutOfRange) {
  const auto err = [](const std::string& r) { return error_of<ReplyError>([&] { parse_weather_reply(r); }); };
  const std::string good_time = " time: 240101083000.500000";
  EXPECT_NE(err("tmp: 1 el: 30" + good_time).find("no \"wind: <value>\""), std::string::npos);
  EXPECT_NE(err("wind: 1 el: 30" + good_time).find("no \"tmp: <value>\""), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1" + good_time).find("no \"el: <value>\""), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el: 30").find("no \"time: <value>\""), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 level: 30" + good_time).find("no \"el:"), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el: 30 el: 31" + good_time).find("\"el:\" occurs 2 times"), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el:" + good_time).find("\"el:\": 'time:' is not a finite"), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el: " ).find("the value is missing"), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: nan el: 30" + good_time).find("\"tmp:\": 'nan' is not a finite"), std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el: 90.5" + good_time).find("\"el:\" 90.5 deg is outside 0 .. 90 deg"),
            std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 1 el: -0.1" + good_time).find("outside 0 .. 90"), std::string::npos);
  EXPECT_NE(err("wind: -1 tmp: 1 el: 30" + good_time).find("\"wind:\" -1 m/s is outside 0 .. 100"),
            std::string::npos);
  EXPECT_NE(err("wind: 1 tmp: 61 el: 30" + good_time).find("outside -60 .. 60 deg C"), std::string::npos);
  const std::string t = err("wind: 1 tmp: 1 el: 30 time: 230229000000");
  EXPECT_NE(t.find("\"time:\" '230229000000': time (yymmddHHMMSS.ffffff, JST): no such date"), std::string::npos) << t;
  EXPECT_EQ(t.rfind("COSMOS reply \"wind: 1 tmp: 1 el: 30 time: 230229000000\": ", 0), 0u) << t;
  // Boundary values are in range.
  EXPECT_EQ(parse_weather_reply("wind: 0 tmp: -60 el: 0" + good_time).elevation_deg, 0.0);
  EXPECT_EQ(parse_weather_reply("wind: 100 tmp: 60 el: 90" + good_time).elevation_deg, 90.0);
}

// ---- limits ----

TEST(CosmosLimits, ConstructorRefusesLooserOrBadLimits) {
  const auto err = [](AxisLimits x, AxisLimits z) {
    return error_of<std::invalid_argument>([&] { OffsetLimiter sut(x, z); });
  };
  EXPECT_NE(err({50.0, 0.05, 0.375}, kCosmosLimitsZ).find("axis X"), std::string::npos);
  EXPECT_NE(err({50.0, 0.05, 0.375}, kCosmosLimitsZ).find("looser than the COSMOS limits"), std::string::npos);
  EXPECT_NE(err(kCosmosLimitsX, {24.0, 0.05, 0.301}).find("axis Z"), std::string::npos);
  EXPECT_NE(err(kCosmosLimitsX, {24.0, 0.01, 0.300}).find("looser"), std::string::npos);
  EXPECT_NE(err({kNaN, 0.05, 0.375}, kCosmosLimitsZ).find("finite"), std::string::npos);
  EXPECT_NE(err({10.0, 0.3, 0.2}, kCosmosLimitsZ).find("step_min exceeds step_max"), std::string::npos);
  EXPECT_NE(err({0.0, 0.05, 0.2}, kCosmosLimitsZ).find("must be > 0"), std::string::npos);
  EXPECT_TRUE(err({10.0, 0.1, 0.2}, {5.0, 0.05, 0.1}).empty());  // tighter is fine
}

TEST(CosmosLimits, StepMaxClampsStepMinSkips) {
  OffsetLimiter sut(kCosmosLimitsX, kCosmosLimitsZ);
  // From 0 towards (1, 1): one step_max per call.
  auto r = sut.apply(1.0, 1.0);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.375);
  EXPECT_DOUBLE_EQ(r.z.offset_mm, 0.300);
  EXPECT_TRUE(r.x.send && r.z.send && r.x.step_clamped && r.z.step_clamped);
  r = sut.apply(1.0, 1.0);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.75);
  EXPECT_DOUBLE_EQ(r.z.offset_mm, 0.6);
  // x: step 0.78 - 0.75 = 0.03 < 0.05, kept and counted; z: step 0, unchanged, not counted.
  r = sut.apply(0.78, 0.6);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.75);
  EXPECT_TRUE(r.x.below_step_min);
  EXPECT_FALSE(r.x.send || r.z.send || r.z.below_step_min || r.any_send());
  // Exactly step_min (0.05) is made on both axes.
  r = sut.apply(0.8, 0.65);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.8);
  EXPECT_DOUBLE_EQ(r.z.offset_mm, 0.65);
  EXPECT_TRUE(r.x.send && r.z.send);
  EXPECT_FALSE(r.x.step_clamped || r.x.below_step_min);
  EXPECT_EQ(sut.counts(Axis::kX).step_clamped, 2u);
  EXPECT_EQ(sut.counts(Axis::kX).below_step_min, 1u);
  EXPECT_EQ(sut.counts(Axis::kZ).step_clamped, 2u);
  EXPECT_EQ(sut.counts(Axis::kZ).below_step_min, 0u);
  // Negative direction: 0.8 -> 0.8 - 0.375 = 0.425.
  r = sut.apply(-5.0, 0.65);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.425);
}

TEST(CosmosLimits, TravelClampedThenStep) {
  OffsetLimiter sut(kCosmosLimitsX, kCosmosLimitsZ);
  sut.rebase(47.9, 23.9);
  // x: 100 -> 48 (travel), step 0.1 <= 0.375: 48. z: -100 -> -24 (travel), step -47.9 -> -0.3: 23.6.
  const auto r = sut.apply(100.0, -100.0);
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 48.0);
  EXPECT_TRUE(r.x.travel_clamped && !r.x.step_clamped);
  EXPECT_DOUBLE_EQ(r.z.offset_mm, 23.6);
  EXPECT_TRUE(r.z.travel_clamped && r.z.step_clamped);
  EXPECT_EQ(sut.counts(Axis::kX).travel_clamped, 1u);
  EXPECT_EQ(sut.counts(Axis::kZ).travel_clamped, 1u);
  // Already at the limit: stays, nothing sent.
  EXPECT_FALSE(sut.apply(49.0, 23.6).x.send);
  // rebase clamps to travel too.
  sut.rebase(60.0, -30.0);
  EXPECT_DOUBLE_EQ(sut.previous_mm(Axis::kX), 48.0);
  EXPECT_DOUBLE_EQ(sut.previous_mm(Axis::kZ), -24.0);
}

TEST(CosmosLimits, GridAndNonFinite) {
  OffsetLimiter sut({10.0, 0.05, 0.33337}, kCosmosLimitsZ);
  EXPECT_DOUBLE_EQ(sut.limits(Axis::kX).step_max_mm, 0.3333);  // rounded down onto the 0.1 um grid
  auto r = sut.apply(0.123456, 0.0);  // sent as 0.1235
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.1235);
  r = sut.apply(5.0, 0.0);  // 0.1235 + 0.3333 = 0.4568
  EXPECT_DOUBLE_EQ(r.x.offset_mm, 0.4568);
  EXPECT_EQ(make_pushsub(Axis::kX, r.x.offset_mm).line, "pushsub x 0.4568\n");
  EXPECT_THROW(sut.apply(kNaN, 0.0), std::invalid_argument);
  EXPECT_THROW(sut.apply(0.0, kInf), std::invalid_argument);
  EXPECT_DOUBLE_EQ(sut.previous_mm(Axis::kX), 0.4568);  // unchanged by the refused request
}

}  // namespace
}  // namespace mao::cosmos
