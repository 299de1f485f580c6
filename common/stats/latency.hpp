#pragma once
// Percentiles of latency samples (pure, standard library): what mao-monitor
// reports and what the actuator logs of its own EPL -> applied latency.

#include <cstddef>
#include <cstdint>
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
};
LatencySummary summarize_latencies(const std::vector<double>& latencies_s);

// "over 3 samples: p50 0.002 ms p99 0.004 ms p99.9 0.004 ms max 0.004 ms"
// ("over 0 samples" when empty); `what` names the samples.
std::string latency_text(const LatencySummary& s, const char* what = "samples");

// Latencies a service measures of itself while it runs: the first `capacity`
// are kept (reserved up front: no allocation on the loop's path), later ones
// only counted.
class LatencyRecorder {
 public:
  explicit LatencyRecorder(std::size_t capacity = std::size_t{1} << 20) { ns_.reserve(capacity); }
  void record(std::int64_t latency_ns) noexcept {
    ++count_;
    if (ns_.size() < ns_.capacity()) ns_.push_back(latency_ns);
  }
  std::size_t count() const noexcept { return count_; }
  bool empty() const noexcept { return count_ == 0; }
  LatencySummary summary() const;  // of the kept ones

 private:
  std::vector<std::int64_t> ns_;
  std::size_t count_ = 0;
};

}  // namespace mao::stats
