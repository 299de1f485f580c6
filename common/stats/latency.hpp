#pragma once
// Percentiles of latency samples (pure, standard library): what mao-monitor
// reports and what the actuator logs of its own EPL -> applied latency.

#include <cstddef>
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

}  // namespace mao::stats
