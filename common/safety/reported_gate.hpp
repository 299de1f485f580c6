#pragma once
// A SampleGate that says what it does (pure: standard library): it admits a
// sample, writes each refusal to a LogSink - the first of each kind at once,
// then at most once a second with the count - and says in one line what it
// refused, for the status detail and for a late input's reason. Every
// periodic sample and command a mao service uses passes one of these
// (README, "Safety"); service::InputGate is this gate on a service's logger.

#include <array>
#include <cstdint>
#include <string>

#include "safety/log_sink.hpp"
#include "safety/sample_gate.hpp"

namespace mao::safety {

class ReportedGate {
 public:
  // `what` names the samples in messages ("EPL sample", "command", ...);
  // `key` names them in the status detail ("epl", "command", ...).
  ReportedGate(std::string what, std::string key, GateLimits limits, LogSink& log);

  // Admits a sample of a type with writer_incarnation, sequence_number and
  // source_time_ns, judged at now_ns (this host's clock).
  template <class Sample>
  Verdict admit(const Sample& s, std::int64_t now_ns) {
    return admit(s.writer_incarnation, s.sequence_number, s.source_time_ns, now_ns);
  }
  Verdict admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns, std::int64_t now_ns);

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
  const SampleGate& gate() const noexcept { return gate_; }
  void forget() noexcept { gate_.forget(); }
  // What the service shell knows about writers (SampleGate): set once.
  void set_evidence(const WriterEvidence* evidence) noexcept { gate_.set_evidence(evidence); }

 private:
  std::string describe(Verdict v, std::uint64_t incarnation, std::uint64_t sequence) const;

  std::string what_, key_;
  SampleGate gate_;
  LogSink& log_;
  std::string last_refusal_;
  std::array<std::int64_t, kVerdictCount> last_logged_ns_{};
  std::array<std::uint64_t, kVerdictCount> unlogged_{};
};

}  // namespace mao::safety
