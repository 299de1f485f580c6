#include "correlator/stream_time_gate.hpp"

#include <stdexcept>
#include <string>

namespace mao::correlator {

const char* to_string(TimeVerdict v) noexcept {
  switch (v) {
    case TimeVerdict::kAccepted: return "accepted";
    case TimeVerdict::kResynchronised: return "resynchronised";
    case TimeVerdict::kAheadOfClock: return "ahead of the receiver's clock";
    case TimeVerdict::kAheadOfStream: return "ahead of the stream's time";
    case TimeVerdict::kBehindStream: return "behind the stream's time";
  }
  return "unknown";
}

StreamTimeGate::StreamTimeGate(TimeGateConfig config) : config_(config) {
  if (config_.max_ahead_of_clock_ns <= 0 || config_.max_jump_ns <= 0) {
    throw std::invalid_argument("stream time gate: bounds must be > 0 ns, got " +
                                std::to_string(config_.max_ahead_of_clock_ns) + " and " +
                                std::to_string(config_.max_jump_ns));
  }
  if (config_.resync_spectra < 1) {
    throw std::invalid_argument("stream time gate: resync_spectra must be >= 1, got " +
                                std::to_string(config_.resync_spectra));
  }
}

TimeCheck StreamTimeGate::refuse(TimeVerdict v, std::int64_t off, std::int64_t t) noexcept {
  if (v == TimeVerdict::kAheadOfClock) {
    ++counters_.ahead_of_clock;
  } else {
    ++counters_.off_stream;
  }
  last_refusal_ = {v, off};
  last_refused_t_ = t;
  return last_refusal_;
}

TimeCheck StreamTimeGate::check(std::int64_t t, std::int64_t now) noexcept {
  if (t - now > config_.max_ahead_of_clock_ns) return refuse(TimeVerdict::kAheadOfClock, t - now, t);
  if (!established_) {
    established_ = true;
    ref_t_ = t;
    ref_now_ = now;
    return {};
  }
  const std::int64_t expected = ref_t_ + (now - ref_now_);
  TimeVerdict v = TimeVerdict::kAccepted;
  std::int64_t off = 0;
  if (t > expected + config_.max_jump_ns) {
    v = TimeVerdict::kAheadOfStream;
    off = t - expected;
  } else if (t < ref_t_ - config_.max_jump_ns) {
    v = TimeVerdict::kBehindStream;
    off = t - ref_t_;
  }
  if (v == TimeVerdict::kAccepted) {
    run_ = 0;
    if (t >= ref_t_) {
      ref_t_ = t;
      ref_now_ = now;
    }
    return {};
  }
  // A run of spectra that agree with each other at a time the stream has not established.
  const bool continues = run_ > 0 && t > run_t_ && t <= run_t_ + (now - run_now_) + config_.max_jump_ns;
  run_ = continues ? run_ + 1 : 1;
  run_t_ = t;
  run_now_ = now;
  if (run_ >= config_.resync_spectra) {
    run_ = 0;
    ref_t_ = t;
    ref_now_ = now;
    ++counters_.resyncs;
    return {TimeVerdict::kResynchronised, off};
  }
  return refuse(v, off, t);
}

}  // namespace mao::correlator
