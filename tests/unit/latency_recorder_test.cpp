// Tests of stats::LatencyRecorder, the bounded-memory latency histogram: its
// bucket layout (checked against bounds worked out by hand), its percentiles
// against the exact ones (stats::percentile over the same samples) within the
// stated relative error 1/128 for several distributions, the exact maximum,
// values out of range counted and reported, and no allocation however many
// values are recorded (global operator new counted in this binary).

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "stats/latency.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_allocations{0};
}  // namespace

// Every allocation of this test binary goes through here; counted while armed.
// (Not inlined: GCC would otherwise pair its malloc with the free of an
// inlined delete and warn, falsely, of a mismatch.)
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace mao::stats {
namespace {

using Sut = LatencyRecorder;

// The recorder's percentiles against the exact ones of the same samples.
void expect_within_stated_error(const std::vector<std::int64_t>& ns, const char* what) {
  Sut sut;
  std::vector<double> seconds;
  seconds.reserve(ns.size());
  for (const auto v : ns) {
    sut.record(v);
    seconds.push_back(static_cast<double>(v) * 1e-9);
  }
  const LatencySummary got = sut.summary();
  const LatencySummary exact = summarize_latencies(seconds);
  ASSERT_EQ(got.count, ns.size()) << what;
  const double e = Sut::kRelativeError;  // 1/128
  EXPECT_NEAR(got.p50_s, exact.p50_s, e * exact.p50_s) << what;
  EXPECT_NEAR(got.p99_s, exact.p99_s, e * exact.p99_s) << what;
  EXPECT_NEAR(got.p999_s, exact.p999_s, e * exact.p999_s) << what;
  EXPECT_EQ(got.max_s, exact.max_s) << what;  // exact: the same double from the same integer
  EXPECT_EQ(got.below_range, 0u);
  EXPECT_EQ(got.above_range, 0u);
}

TEST(LatencyRecorder, BucketsTileTheRangeWithWidthAtMostOneSixtyFourthOfTheirLowerBound) {
  EXPECT_EQ(Sut::kBucketCount, 1856u);        // 128 exact + 27 octaves (2^7 .. 2^34) x 64
  EXPECT_EQ(Sut::kMaxRangeNs, 17179869184);    // 2^34 ns = 17.18 s, above the 10 s asked for
  EXPECT_EQ(Sut::bucket_lower_ns(0), 0);
  EXPECT_EQ(Sut::bucket_upper_ns(Sut::kBucketCount - 1), Sut::kMaxRangeNs);
  for (std::size_t b = 0; b < Sut::kBucketCount; ++b) {
    const auto lower = Sut::bucket_lower_ns(b);
    const auto upper = Sut::bucket_upper_ns(b);
    ASSERT_EQ(Sut::bucket_of(lower), b);
    ASSERT_EQ(Sut::bucket_of(upper - 1), b);
    if (b + 1 < Sut::kBucketCount) {
      ASSERT_EQ(upper, Sut::bucket_lower_ns(b + 1));
    }
    // Width 1 below 128 ns (exact); above, width / lower <= 1/64, so the
    // middle is within 1/128 of any value in the bucket.
    if (lower < 128) {
      ASSERT_EQ(upper - lower, 1);
    } else {
      ASSERT_LE(static_cast<double>(upper - lower) / static_cast<double>(lower), 1.0 / 64.0) << b;
    }
  }
  // By hand: 1000 ns is in [512, 1024), width 512/64 = 8: bucket [1000, 1008).
  EXPECT_EQ(Sut::bucket_lower_ns(Sut::bucket_of(1000)), 1000);
  EXPECT_EQ(Sut::bucket_upper_ns(Sut::bucket_of(1000)), 1008);
  // 50 ms = 5e7 ns is in [2^25, 2^26), width 2^19 = 524288; 5e7 / 524288 = 95.37:
  // bucket [95 x 524288, 96 x 524288) = [49807360, 50331648).
  EXPECT_EQ(Sut::bucket_lower_ns(Sut::bucket_of(50'000'000)), 49'807'360);
  EXPECT_EQ(Sut::bucket_upper_ns(Sut::bucket_of(50'000'000)), 50'331'648);
}

TEST(LatencyRecorder, FourValuesSummariseToTheHandWorkedPercentilesAndText) {
  Sut sut;
  EXPECT_TRUE(sut.empty());
  for (std::int64_t ns : {4'000'000, 1'000'000, 3'000'000, 2'000'000}) sut.record(ns);
  EXPECT_EQ(sut.count(), 4u);
  EXPECT_FALSE(sut.empty());
  // Bucket middles (lower + (width - 1) / 2), by hand:
  //   1 ms: [999424, 1007616)  -> 1003519.5
  //   2 ms: [1998848, 2015232) -> 2007039.5
  //   3 ms: [2981888, 3014656) -> 2998271.5
  //   4 ms: [3997696, 4030464) -> 4014079.5, clamped to the exact max 4000000
  // p50: rank 1.5 -> (2007039.5 + 2998271.5) / 2 = 2502655.5 ns (exact 2.5 ms)
  // p99: rank 2.97 -> 2998271.5 + 0.97 (4000000 - 2998271.5) = 3969948.145 ns
  // p99.9: rank 2.997 -> 2998271.5 + 0.997 x 1001728.5 = 3996994.8145 ns
  const auto s = sut.summary();
  EXPECT_EQ(s.count, 4u);
  EXPECT_NEAR(s.p50_s, 2502655.5e-9, 1e-15);
  EXPECT_NEAR(s.p99_s, 3969948.145e-9, 1e-15);
  EXPECT_NEAR(s.p999_s, 3996994.8145e-9, 1e-15);
  EXPECT_DOUBLE_EQ(s.max_s, 0.004);
  EXPECT_EQ(latency_text(s, "commands"),
            "over 4 commands: p50 2.503 ms p99 3.970 ms p99.9 3.997 ms max 4.000 ms");
  EXPECT_EQ(latency_text(Sut{}.summary()), "over 0 samples: p50 nan ms p99 nan ms p99.9 nan ms max nan ms");
}

TEST(LatencyRecorder, UniformLatenciesAreWithinTheStatedErrorOfTheExactPercentiles) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> uniform(1'000, 10'000'000);  // 1 us .. 10 ms
  std::vector<std::int64_t> ns(200'000);
  for (auto& v : ns) v = uniform(rng);
  expect_within_stated_error(ns, "uniform 1 us .. 10 ms");
}

TEST(LatencyRecorder, HeavyTailedLatenciesAreWithinTheStatedErrorOfTheExactPercentiles) {
  // Pareto with x_m = 50 us and shape 1.2 (infinite variance), capped at 10 s:
  // the p99.9 lands in the tens of milliseconds, the max in seconds.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::int64_t> ns(200'000);
  for (auto& v : ns) {
    const double x = 50'000.0 / std::pow(1.0 - u(rng), 1.0 / 1.2);
    v = static_cast<std::int64_t>(std::min(x, 1e10));
  }
  expect_within_stated_error(ns, "Pareto 50 us, shape 1.2");
  // And a log-normal one (median 80 us, sigma 1.5).
  std::lognormal_distribution<double> lognormal(std::log(80'000.0), 1.5);
  for (auto& v : ns) v = static_cast<std::int64_t>(std::min(lognormal(rng), 1e10));
  expect_within_stated_error(ns, "log-normal median 80 us");
}

TEST(LatencyRecorder, AConstantIsReportedExactly) {
  // Every percentile of a constant is the constant: the bucket middle is
  // clamped to the exact minimum and maximum.
  for (std::int64_t c : {0LL, 17LL, 2'000'000LL, 9'999'999'999LL}) {
    Sut sut;
    for (int k = 0; k < 1000; ++k) sut.record(c);
    const auto s = sut.summary();
    const double expected = static_cast<double>(c) * 1e-9;
    EXPECT_EQ(s.p50_s, expected) << c;
    EXPECT_EQ(s.p99_s, expected) << c;
    EXPECT_EQ(s.p999_s, expected) << c;
    EXPECT_EQ(s.max_s, expected) << c;
  }
  // Below 128 ns each value has its own bucket: exact, any distribution.
  std::vector<std::int64_t> small;
  for (std::int64_t v = 0; v < 128; ++v) small.push_back((v * 37) % 128);
  Sut sut;
  std::vector<double> seconds;
  for (const auto v : small) {
    sut.record(v);
    seconds.push_back(static_cast<double>(v) * 1e-9);
  }
  EXPECT_NEAR(sut.summary().p50_s, percentile(seconds, 50.0), 1e-21);
  EXPECT_NEAR(sut.summary().p99_s, percentile(seconds, 99.0), 1e-21);
}

TEST(LatencyRecorder, ValuesOutsideTheRangeAreCountedAndReportedAsTheExactExtremes) {
  Sut sut;
  for (int k = 0; k < 10; ++k) sut.record(-5'000'000);  // -5 ms: another host's clock is ahead
  for (int k = 0; k < 985; ++k) sut.record(100'000);    // 0.1 ms
  for (int k = 0; k < 5; ++k) sut.record(20'000'000'000 + k);  // 20 s and a bit: beyond 2^34 ns
  const auto s = sut.summary();
  EXPECT_EQ(s.count, 1000u);
  EXPECT_EQ(s.below_range, 10u);
  EXPECT_EQ(s.above_range, 5u);
  EXPECT_DOUBLE_EQ(s.max_s, 20.000000004);  // exact
  // p50 (rank 499.5) and p99 (rank 989.01) fall among the 0.1 ms ones (ranks
  // 10 .. 994), one bucket [99328, 100352): its middle 99839.5 ns, within
  // 1/128 of 0.1 ms.
  EXPECT_NEAR(s.p50_s, 99839.5e-9, 1e-15);
  EXPECT_NEAR(s.p99_s, 99839.5e-9, 1e-15);
  // p99.9: rank 998.001, between two of the values above the range: the max.
  EXPECT_DOUBLE_EQ(s.p999_s, 20.000000004);
  // Negative latencies are impossible: the figures are not printed.
  EXPECT_EQ(latency_text(s, "commands"), "over 1000 commands: clock offset suspected: 10 of 1000 negative (min -5.000 ms)");
  // A rank among the negative ones reports the exact minimum: p50 of -3 and
  // -7 ns interpolates between ranks 0 and 1, both below the range: -7 ns.
  Sut negative;
  negative.record(-3);
  negative.record(-7);
  EXPECT_DOUBLE_EQ(negative.summary().p50_s, -7e-9);
  EXPECT_DOUBLE_EQ(negative.summary().max_s, -3e-9);
  EXPECT_EQ(latency_text(negative.summary()), "over 2 samples: clock offset suspected: 2 of 2 negative (min -0.000 ms)");
}

// Clock offset detection (README "Deploying at the observatory"): a latency
// between two hosts' clocks that is negative or beyond kLatencyBoundS (1 s) is
// reported as a suspected offset instead of a figure; plausible ones print.
TEST(ClockOffset, NegativeOrBeyondTheBoundIsSuspectedAndNotPrinted) {
  // The reader's clock 52 ms behind the writer's: 0.1 ms latencies read -51.9 ms.
  Sut behind;
  for (int k = 0; k < 100; ++k) behind.record(100'000 - 52'000'000);
  EXPECT_EQ(clock_offset_suspicion(behind.summary()), "100 of 100 negative (min -51.900 ms)");
  // The reader's clock 2 s ahead: 2.0001 s, beyond the 1 s bound.
  Sut ahead;
  for (int k = 0; k < 100; ++k) ahead.record(2'000'100'000);
  EXPECT_EQ(latency_text(ahead.summary(), "commands"),
            "over 100 commands: clock offset suspected: max 2.000 s beyond the 1.000 s bound");
  // The same through the exact summary, and the plausible case.
  EXPECT_EQ(clock_offset_suspicion(summarize_latencies({0.001, -0.002, 0.003})), "1 of 3 negative (min -2.000 ms)");
  EXPECT_EQ(clock_offset_suspicion(summarize_latencies({0.001, 0.9})), "");
  EXPECT_EQ(clock_offset_suspicion(summarize_latencies({0.001, 1.2})), "max 1.200 s beyond the 1.000 s bound");
  Sut fine;
  fine.record(100'000);
  EXPECT_EQ(latency_text(fine.summary()), "over 1 samples: p50 0.100 ms p99 0.100 ms p99.9 0.100 ms max 0.100 ms");
  EXPECT_EQ(clock_offset_suspicion(Sut().summary()), "") << "no samples, no suspicion";
}

TEST(LatencyRecorder, MemoryIsFixedAndRecordingNeverAllocates) {
  // The counters are in the object: 1856 x 8 bytes plus a few counters.
  EXPECT_LT(sizeof(Sut), 15'000u);
  Sut sut;
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::int64_t> any(-1'000'000, 30'000'000'000);
  std::vector<std::int64_t> values(1'000'000);
  for (auto& v : values) v = any(rng);
  g_allocations = 0;
  g_counting = true;
  for (const auto v : values) sut.record(v);  // 1e6 values: ~17 min at 1 kHz
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0u);
  EXPECT_EQ(sut.count(), 1'000'000u);
}

TEST(LatencyRecorder, ResetForgetsEveryValue) {
  Sut sut;
  sut.record(-1);
  sut.record(5'000'000);
  sut.record(40'000'000'000);
  sut.reset();
  EXPECT_TRUE(sut.empty());
  const auto s = sut.summary();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.below_range, 0u);
  EXPECT_EQ(s.above_range, 0u);
  EXPECT_TRUE(std::isnan(s.p50_s));
  sut.record(1'000);  // a fresh minimum and maximum, not the old ones
  EXPECT_DOUBLE_EQ(sut.summary().max_s, 1e-6);
  EXPECT_DOUBLE_EQ(sut.summary().p50_s, 1e-6);
}

}  // namespace
}  // namespace mao::stats
