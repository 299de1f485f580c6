#pragma once
// A service's adapter around safety::SampleGate (the pure rule: freshness
// against this host's clock, order within one writer incarnation, one writer
// per stream): it admits a sample, logs each refusal - the first of each kind
// at once, then at most once a second with the count - and says in one line
// what it refused, for the status detail and for a late input's reason.
// Every periodic sample and command a mao service uses passes one of these
// (README, "Safety").

#include <spdlog/spdlog.h>

#include <array>
#include <cstdint>
#include <string>

#include "safety/sample_gate.hpp"

namespace mao::service {

// Limits for a stream a service follows without a deadline of its own
// (elevation, disturbance, the drive's state): refused beyond the clock skew
// bound ahead or max_age_s behind this host's clock; another writer takes
// over after silence_s without an accepted sample.
inline safety::GateLimits follow_limits(double max_clock_skew_s, double max_age_s = 10.0, double silence_s = 2.0) {
  return {.max_future_s = max_clock_skew_s, .max_age_s = max_age_s, .writer_silence_s = silence_s};
}

class InputGate {
 public:
  // `what` names the samples in messages ("EPL sample", "command", ...);
  // `key` names them in the status detail ("epl", "command", ...).
  InputGate(std::string what, std::string key, safety::GateLimits limits, spdlog::logger& log);

  // Admits a sample of an IDL type with writer_incarnation, sequence_number
  // and source_time_ns, judged at now_ns (this host's clock).
  template <class Sample>
  safety::Verdict admit(const Sample& s, std::int64_t now_ns) {
    return admit(s.writer_incarnation, s.sequence_number, s.source_time_ns, now_ns);
  }
  safety::Verdict admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns,
                        std::int64_t now_ns);

  // "" when nothing was refused; else e.g.
  // "epl_refused=3(future=1,old=0,not_newer=2,second_writer=0)".
  std::string detail() const;
  // The last refusal in words ("" when none), e.g. "EPL sample 17 refused:
  // from the future by 86400.000 s (clock skew bound 0.050 s)".
  const std::string& last_refusal() const noexcept { return last_refusal_; }
  // Whether a second writer was refused within the last window_s.
  bool second_writer_live(double window_s, std::int64_t now_ns) const noexcept {
    return gate_.second_writer_seen_within(window_s, now_ns);
  }
  const safety::SampleGate& gate() const noexcept { return gate_; }
  void forget() noexcept { gate_.forget(); }

 private:
  std::string describe(safety::Verdict v, std::uint64_t incarnation, std::uint64_t sequence) const;

  std::string what_, key_;
  safety::SampleGate gate_;
  spdlog::logger& log_;
  std::string last_refusal_;
  std::array<std::int64_t, safety::kVerdictCount> last_logged_ns_{};
  std::array<std::uint64_t, safety::kVerdictCount> unlogged_{};
};

}  // namespace mao::service
