#include "stats/latency.hpp"

#include <algorithm>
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
  return s;
}

std::string latency_text(const LatencySummary& s, const char* what) {
  char text[160];
  std::snprintf(text, sizeof text, "over %zu %s: p50 %.3f ms p99 %.3f ms p99.9 %.3f ms max %.3f ms", s.count, what,
                s.p50_s * 1e3, s.p99_s * 1e3, s.p999_s * 1e3, s.max_s * 1e3);
  return text;
}

LatencySummary LatencyRecorder::summary() const {
  std::vector<double> s;
  s.reserve(ns_.size());
  for (const auto ns : ns_) s.push_back(static_cast<double>(ns) * 1e-9);
  return summarize_latencies(s);
}

}  // namespace mao::stats
