#include "safety/sample_gate.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mao::safety {

namespace {
void require(bool ok, const char* name, double value, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string(name) + " = " + std::to_string(value) + ": " + rule);
}
// a - b in ns, saturated instead of overflowing (a forged time may be
// anything); the rules compare whole nanoseconds, so a bound is exact.
std::int64_t ns_between(std::int64_t a, std::int64_t b) noexcept {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(a, b, &d)) {
    return a > b ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
  }
  return d;
}

// A bound in s as whole ns (infinity and anything beyond 292 years: no bound).
std::int64_t bound_ns(double s) noexcept {
  if (!(s < 9.2e9)) return std::numeric_limits<std::int64_t>::max();
  return static_cast<std::int64_t>(std::llround(s * 1e9));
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

SampleGate::SampleGate(GateLimits limits, const WriterEvidence* evidence)
    : limits_(limits),
      evidence_(evidence),
      max_future_ns_(bound_ns(limits.max_future_s)),
      max_age_ns_(bound_ns(limits.max_age_s)),
      takeover_ns_(bound_ns(limits.takeover_s)) {
  require(limits_.max_future_s >= 0.0 && !std::isnan(limits_.max_future_s), "max_future_s", limits_.max_future_s,
          "must be >= 0");
  require(limits_.max_age_s > 0.0, "max_age_s", limits_.max_age_s, "must be > 0");
  require(limits_.takeover_s > 0.0 && std::isfinite(limits_.takeover_s), "takeover_s", limits_.takeover_s,
          "must be > 0 and finite");
}

Verdict SampleGate::admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns,
                          std::int64_t now_ns) noexcept {
  auto verdict = [this](Verdict v) {
    ++counts_[static_cast<std::size_t>(v)];
    return v;
  };
  const std::int64_t ahead_ns = ns_between(source_time_ns, now_ns);
  if (ahead_ns > max_future_ns_) {
    last_offset_s_ = static_cast<double>(ahead_ns) * 1e-9;
    return verdict(Verdict::kFromFuture);
  }
  if (ns_between(now_ns, source_time_ns) > max_age_ns_) {
    last_offset_s_ = static_cast<double>(ahead_ns) * 1e-9;
    return verdict(Verdict::kTooOld);
  }
  TakeOver why = TakeOver::kFirst;
  if (have_writer_ && incarnation != incarnation_) {
    if (ns_between(now_ns, last_accept_now_ns_) > takeover_ns_) {
      why = TakeOver::kSilent;
    } else if (evidence_ != nullptr && evidence_->gone(incarnation_, now_ns)) {
      why = TakeOver::kGone;
    } else if (evidence_ != nullptr && evidence_->accepted(incarnation, now_ns)) {
      why = TakeOver::kAccepted;
    } else {
      second_seen_ = true;
      second_writer_ = incarnation;
      second_writer_now_ns_ = now_ns;
      return verdict(Verdict::kSecondWriter);
    }
  }
  Verdict v = Verdict::kAccepted;
  if (!have_writer_ || incarnation != incarnation_) {
    v = Verdict::kNewWriter;
    takeover_ = why;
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
  return ns_between(now_ns, second_writer_now_ns_) <= bound_ns(window_s);
}

std::uint64_t SampleGate::refused() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < kVerdictCount; ++i) {
    if (!accepted(static_cast<Verdict>(i))) n += counts_[i];
  }
  return n;
}

}  // namespace mao::safety
