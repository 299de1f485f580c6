#include "correlator/backlog_gate.hpp"

#include <stdexcept>
#include <string>

namespace mao::correlator {

BacklogGate::BacklogGate(BacklogGateConfig config) : config_(config) {
  if (config_.period_ns <= 0) {
    throw std::invalid_argument("backlog gate: period_ns must be > 0, got " + std::to_string(config_.period_ns));
  }
  if (config_.stale_after_ns <= 0) {
    throw std::invalid_argument("backlog gate: stale_after_ns must be > 0, got " + std::to_string(config_.stale_after_ns));
  }
  if (config_.resume_age_ns <= 0 || config_.resume_age_ns > config_.stale_after_ns) {
    throw std::invalid_argument("backlog gate: resume_age_ns must be in (0, stale_after_ns " +
                                std::to_string(config_.stale_after_ns) + "], got " +
                                std::to_string(config_.resume_age_ns));
  }
}

std::int64_t BacklogGate::period_end_ns(std::int64_t t) const noexcept {
  const std::int64_t rel = t - config_.period_origin_ns;
  std::int64_t k = rel / config_.period_ns;
  if (rel % config_.period_ns != 0 && rel < 0) --k;  // floor
  return config_.period_origin_ns + (k + 1) * config_.period_ns;
}

bool BacklogGate::drop(std::int64_t t, std::int64_t now, std::int64_t stream_floor) noexcept {
  if (t < stream_floor) return false;  // not the stream's backlog: the time gate's to judge
  if (dropping_) {
    if (now - t <= config_.resume_age_ns) {
      dropping_ = false;
      return false;
    }
  } else {
    if (now - period_end_ns(t) <= config_.stale_after_ns) return false;
    dropping_ = true;
    ++counters_.backlogs;
  }
  ++counters_.dropped;
  if (t > last_dropped_ns_) last_dropped_ns_ = t;
  last_dropped_age_ns_ = now - t;
  return true;
}

}  // namespace mao::correlator
