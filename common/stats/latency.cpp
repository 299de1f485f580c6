#include "stats/latency.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>

namespace mao::stats {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(rank));
  if (i + 1 >= v.size()) return v.back();
  const double f = rank - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

LatencySummary summarize_latencies(const std::vector<double>& latencies_s) {
  LatencySummary s{latencies_s.size(), kNaN, kNaN, kNaN, kNaN};
  if (latencies_s.empty()) return s;
  s.p50_s = percentile(latencies_s, 50.0);
  s.p99_s = percentile(latencies_s, 99.0);
  s.p999_s = percentile(latencies_s, 99.9);
  s.max_s = *std::max_element(latencies_s.begin(), latencies_s.end());
  s.min_s = *std::min_element(latencies_s.begin(), latencies_s.end());
  s.below_range = static_cast<std::size_t>(std::count_if(latencies_s.begin(), latencies_s.end(), [](double v) { return v < 0.0; }));
  return s;
}

std::string clock_offset_suspicion(const LatencySummary& s, double bound_s) {
  if (s.count == 0) return {};
  char text[160];
  if (s.below_range > 0) {
    std::snprintf(text, sizeof text, "%zu of %zu negative (min %.3f ms)", s.below_range, s.count, s.min_s * 1e3);
    return text;
  }
  if (s.max_s > bound_s) {
    std::snprintf(text, sizeof text, "max %.3f s beyond the %.3f s bound", s.max_s, bound_s);
    return text;
  }
  return {};
}

std::string latency_text(const LatencySummary& s, const char* what) {
  char text[240];
  if (const std::string why = clock_offset_suspicion(s); !why.empty()) {
    std::snprintf(text, sizeof text, "over %zu %s: clock offset suspected: %s", s.count, what, why.c_str());
    return text;
  }
  std::snprintf(text, sizeof text, "over %zu %s: p50 %.3f ms p99 %.3f ms p99.9 %.3f ms max %.3f ms",
                           s.count, what, s.p50_s * 1e3, s.p99_s * 1e3, s.p999_s * 1e3, s.max_s * 1e3);
  return text;
}

// ------------------------------------------------------------ LatencyRecorder

std::size_t LatencyRecorder::bucket_of(std::int64_t ns) noexcept {
  const auto v = static_cast<std::uint64_t>(ns);
  if (v < static_cast<std::uint64_t>(kSubBuckets)) return static_cast<std::size_t>(v);
  // v in [2^e, 2^(e+1)): its top kSubBucketBits + 1 bits (64..127) pick the
  // bucket within the octave, `shift` numbers the octave.
  const int e = static_cast<int>(std::bit_width(v)) - 1;
  const int shift = e - kSubBucketBits;
  return static_cast<std::size_t>(shift) * static_cast<std::size_t>(kSubBuckets) +
         static_cast<std::size_t>(v >> shift);
}

std::int64_t LatencyRecorder::bucket_lower_ns(std::size_t bucket) noexcept {
  const auto sub = static_cast<std::size_t>(kSubBuckets);
  if (bucket < 2 * sub) return static_cast<std::int64_t>(bucket);
  const std::size_t shift = bucket / sub - 1;
  const std::size_t mantissa = bucket - shift * sub;  // 64..127
  return static_cast<std::int64_t>(mantissa) << shift;
}

std::int64_t LatencyRecorder::bucket_upper_ns(std::size_t bucket) noexcept {
  const auto sub = static_cast<std::size_t>(kSubBuckets);
  if (bucket < 2 * sub) return static_cast<std::int64_t>(bucket) + 1;
  const std::size_t shift = bucket / sub - 1;
  const std::size_t mantissa = bucket - shift * sub;
  return static_cast<std::int64_t>(mantissa + 1) << shift;
}

void LatencyRecorder::record(std::int64_t latency_ns) noexcept {
  if (count_ == 0) {
    min_ns_ = latency_ns;
    max_ns_ = latency_ns;
  } else {
    min_ns_ = std::min(min_ns_, latency_ns);
    max_ns_ = std::max(max_ns_, latency_ns);
  }
  ++count_;
  if (latency_ns < 0) {
    ++below_range_;
  } else if (latency_ns >= kMaxRangeNs) {
    ++above_range_;
  } else {
    ++buckets_[bucket_of(latency_ns)];
  }
}

void LatencyRecorder::reset() noexcept {
  buckets_.fill(0);
  count_ = 0;
  below_range_ = 0;
  above_range_ = 0;
  min_ns_ = 0;
  max_ns_ = 0;
}

// The value of the rank-th smallest (0-based) as the histogram knows it.
double LatencyRecorder::value_at_rank_ns(std::size_t rank) const noexcept {
  if (rank < below_range_) return static_cast<double>(min_ns_);
  std::size_t seen = below_range_;
  for (std::size_t b = 0; b < kBucketCount; ++b) {
    seen += buckets_[b];
    if (rank < seen) {
      const std::int64_t lower = bucket_lower_ns(b);
      const std::int64_t width = bucket_upper_ns(b) - lower;
      // The middle of the integers lower .. upper - 1; exact for width 1.
      const double middle = static_cast<double>(lower) + 0.5 * static_cast<double>(width - 1);
      return std::clamp(middle, static_cast<double>(min_ns_), static_cast<double>(max_ns_));
    }
  }
  return static_cast<double>(max_ns_);  // among the values above the range
}

LatencySummary LatencyRecorder::summary() const {
  LatencySummary s{count_, kNaN, kNaN, kNaN, kNaN, below_range_, above_range_};
  if (count_ == 0) return s;
  auto at = [this](double p) {
    const double rank = p / 100.0 * static_cast<double>(count_ - 1);
    const auto i = static_cast<std::size_t>(std::floor(rank));
    const double low = value_at_rank_ns(i);
    if (i + 1 >= count_) return low * 1e-9;
    const double f = rank - static_cast<double>(i);
    return (low + f * (value_at_rank_ns(i + 1) - low)) * 1e-9;
  };
  s.p50_s = at(50.0);
  s.p99_s = at(99.0);
  s.p999_s = at(99.9);
  s.max_s = static_cast<double>(max_ns_) * 1e-9;
  s.min_s = static_cast<double>(min_ns_) * 1e-9;
  return s;
}

}  // namespace mao::stats
