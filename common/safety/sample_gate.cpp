#include "safety/sample_gate.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mao::safety {

namespace {
void require(bool ok, const char* name, double value, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string(name) + " = " + std::to_string(value) + ": " + rule);
}
}  // namespace

const char* to_string(Verdict v) noexcept {
  switch (v) {
    case Verdict::kAccepted: return "accepted";
    case Verdict::kNewWriter: return "new writer";
    case Verdict::kFromFuture: return "from the future";
    case Verdict::kTooOld: return "too old";
    case Verdict::kNotNewer: return "not newer";
    case Verdict::kSecondWriter: return "second writer";
  }
  return "?";
}

SampleGate::SampleGate(GateLimits limits) : limits_(limits) {
  require(limits_.max_future_s >= 0.0 && !std::isnan(limits_.max_future_s), "max_future_s", limits_.max_future_s,
          "must be >= 0");
  require(limits_.max_age_s > 0.0, "max_age_s", limits_.max_age_s, "must be > 0");
  require(limits_.writer_silence_s > 0.0 && std::isfinite(limits_.writer_silence_s), "writer_silence_s",
          limits_.writer_silence_s, "must be > 0 and finite");
}

Verdict SampleGate::admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns,
                          std::int64_t now_ns) noexcept {
  auto verdict = [this](Verdict v) {
    ++counts_[static_cast<std::size_t>(v)];
    return v;
  };
  // Differences in double seconds: exact enough (ns resolution over years is
  // not needed), and no signed overflow for any pair of int64 times.
  const double offset_s = (static_cast<double>(source_time_ns) - static_cast<double>(now_ns)) * 1e-9;
  if (offset_s > limits_.max_future_s) {
    last_offset_s_ = offset_s;
    return verdict(Verdict::kFromFuture);
  }
  if (-offset_s > limits_.max_age_s) {
    last_offset_s_ = offset_s;
    return verdict(Verdict::kTooOld);
  }
  if (have_writer_ && incarnation != incarnation_) {
    const double silence_s = (static_cast<double>(now_ns) - static_cast<double>(last_accept_now_ns_)) * 1e-9;
    if (silence_s <= limits_.writer_silence_s) {
      second_seen_ = true;
      second_writer_ = incarnation;
      second_writer_now_ns_ = now_ns;
      return verdict(Verdict::kSecondWriter);
    }
  }
  Verdict v = Verdict::kAccepted;
  if (!have_writer_ || incarnation != incarnation_) {
    v = Verdict::kNewWriter;
  } else if (sequence <= sequence_ || source_time_ns <= source_time_ns_) {
    return verdict(Verdict::kNotNewer);
  }
  have_writer_ = true;
  incarnation_ = incarnation;
  sequence_ = sequence;
  source_time_ns_ = source_time_ns;
  last_accept_now_ns_ = now_ns;
  return verdict(v);
}

bool SampleGate::second_writer_seen_within(double window_s, std::int64_t now_ns) const noexcept {
  if (!second_seen_) return false;
  return (static_cast<double>(now_ns) - static_cast<double>(second_writer_now_ns_)) * 1e-9 <= window_s;
}

std::uint64_t SampleGate::refused() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < kVerdictCount; ++i) {
    if (!accepted(static_cast<Verdict>(i))) n += counts_[i];
  }
  return n;
}

}  // namespace mao::safety
