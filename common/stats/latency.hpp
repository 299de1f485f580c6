#pragma once
// Percentiles of latency samples (pure, standard library): what mao-monitor
// reports and what the controller and the actuator log of their own
// EPL -> received / written / applied latencies.
//
// Two ways to get them:
//   - percentile() / summarize_latencies(): exact, over a vector the caller
//     holds (tests, offline analysis);
//   - LatencyRecorder: a fixed-size log-linear histogram for a service that
//     records for as long as it runs (a night at 1 kHz is 4e7 samples): its
//     memory is fixed at construction, record() never allocates, and the
//     percentiles it reports carry a stated quantisation error (below).

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace mao::stats {

// p in [0, 100] of `values` (any order), linear interpolation (numpy's
// default); NaN when empty.
double percentile(std::vector<double> values, double p);

struct LatencySummary {
  std::size_t count = 0;
  double p50_s;  // NaN when count == 0
  double p99_s;
  double p999_s;
  double max_s;
  // Counted in `count` but outside the recorder's range: a negative latency
  // (the clocks of two hosts disagree; an exact summary counts these too) and
  // one of kMaxRangeNs or more (LatencyRecorder only).
  std::size_t below_range = 0;
  std::size_t above_range = 0;
  double min_s = std::numeric_limits<double>::quiet_NaN();
};
LatencySummary summarize_latencies(const std::vector<double>& latencies_s);

// A latency taken between two hosts' clocks (stamped by the writer, read by
// the reader's clock) is the network's delay plus the clocks' offset. It is
// impossible when negative, or beyond kLatencyBoundS: every input the loop
// uses is refused by its gate long before that (the EPL deadline plus the
// clock skew bound is 0.8 s at the group's 0.5 s period), so such a figure
// says "the clocks disagree", not "the network is slow". Returns why the
// figures are impossible ("3 of 100 negative (min -52.000 ms)"), or empty.
// An offset smaller than the true latency and the bound cannot be seen this
// way: the hosts' clocks must be synchronised (README, "Deploying at the
// observatory").
inline constexpr double kLatencyBoundS = 1.0;
std::string clock_offset_suspicion(const LatencySummary& s, double bound_s = kLatencyBoundS);

// "over 3 samples: p50 0.002 ms p99 0.004 ms p99.9 0.004 ms max 0.004 ms"
// ("over 0 samples" when empty); `what` names the samples. Values outside a
// recorder's range (negative, or 17.18 s and more) are impossible figures
// (clock_offset_suspicion), which are not printed: "over 3 samples: clock offset
// suspected: 3 of 3 negative (min -52.000 ms)".
std::string latency_text(const LatencySummary& s, const char* what = "samples");

// Latencies a service measures of itself while it runs, every one of them
// counted, in bounded memory.
//
// A log-linear histogram of nanoseconds (the layout of HdrHistogram, written
// here from that description): values 0..127 ns have a bucket each (exact);
// above, every power of two [2^e, 2^(e+1)) is split into kSubBuckets = 64
// equal buckets of width 2^e / 64, up to kMaxRangeNs = 2^34 ns (17.18 s),
// which covers the 1 us .. 10 s of a loop's latencies. kBucketCount = 1856
// counters, 14.8 KB, held in the object: no allocation ever.
//
// Quantisation: a percentile is computed as stats::percentile does (rank
// p/100 (n-1), linear interpolation between the two neighbouring ranks), with
// each rank's value taken as the middle of its bucket, clamped to the exact
// minimum and maximum. The middle of a bucket [L, L + w) is within
// (w/2) / L <= 1/128 = 0.78 % of any value in it, so every percentile of
// values in [0, kMaxRangeNs) is within kRelativeError = 1/128 of the exact
// one (relative), and exact below 128 ns. The maximum is exact.
//
// Out of range: a negative value (a clock difference between hosts) and one
// of kMaxRangeNs or more are counted (below_range / above_range) and not
// lost: a rank that falls among them reports the exact minimum / maximum.
class LatencyRecorder {
 public:
  static constexpr int kSubBucketBits = 6;
  static constexpr std::int64_t kSubBuckets = std::int64_t{1} << kSubBucketBits;  // 64
  static constexpr int kMaxExponent = 33;  // the top octave [2^33, 2^34) ns
  static constexpr std::int64_t kMaxRangeNs = std::int64_t{1} << (kMaxExponent + 1);
  static constexpr std::size_t kBucketCount =
      static_cast<std::size_t>(2 * kSubBuckets + (kMaxExponent - kSubBucketBits) * kSubBuckets);
  static constexpr double kRelativeError = 1.0 / static_cast<double>(2 * kSubBuckets);

  LatencyRecorder() = default;

  void record(std::int64_t latency_ns) noexcept;
  std::size_t count() const noexcept { return count_; }
  bool empty() const noexcept { return count_ == 0; }
  // Of every value recorded since construction or reset(). O(kBucketCount).
  LatencySummary summary() const;
  // Forgets every value (an interval's figures start afresh).
  void reset() noexcept;

  // The bucket of a value in [0, kMaxRangeNs) and the bucket's bounds [lower, upper).
  static std::size_t bucket_of(std::int64_t ns) noexcept;
  static std::int64_t bucket_lower_ns(std::size_t bucket) noexcept;
  static std::int64_t bucket_upper_ns(std::size_t bucket) noexcept;

 private:
  double value_at_rank_ns(std::size_t rank) const noexcept;

  std::array<std::uint64_t, kBucketCount> buckets_{};
  std::size_t count_ = 0;
  std::size_t below_range_ = 0;
  std::size_t above_range_ = 0;
  std::int64_t min_ns_ = 0;  // meaningful when count_ > 0
  std::int64_t max_ns_ = 0;
};

}  // namespace mao::stats
