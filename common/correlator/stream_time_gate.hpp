#pragma once
// Plausibility of a spectrum's time against the receiver's clock and the
// stream's own established time. A spectrum that fails is refused (counted,
// with how far off it was) and NEVER becomes the reference later spectra are
// judged against, so one corrupt or replayed time cannot blind the stream.
//
// For a spectrum at time t (VDIF UTC ns, start of its integration) checked at
// the receiver's UTC clock `now`:
//  1. t - now > max_ahead_of_clock_ns: refused kAheadOfClock. A spectrum
//     arrives after its integration ends, so any t ahead of the clock is the
//     correlator's clock skew (or a corrupt time); the bound is the skew
//     allowed. The clock is the authority: nothing resynchronises this.
//  2. The stream's time is the newest accepted t (t_ref, accepted at now_ref);
//     it is expected to advance with the clock: t_exp = t_ref + (now - now_ref).
//     t > t_exp + max_jump_ns: refused kAheadOfStream; t < t_ref - max_jump_ns:
//     refused kBehindStream. Reordering within max_jump_ns passes (the
//     estimator counts a spectrum of a period already closed as late), as does
//     a stream that resumes after a pause in step with the clock.
//  3. resync_spectra consecutive refused (2.) spectra with increasing times
//     that agree with each other (each within max_jump_ns of the previous one
//     advanced by the clock) are a real jump of the stream's time (e.g. a
//     restarted correlator): the last of them is accepted as
//     kResynchronised and becomes the reference. An accepted spectrum breaks
//     the run.
// The first spectrum that passes 1. establishes the stream's time.
// check() does not allocate, throw or log.

#include <cstdint>

namespace mao::correlator {

struct TimeGateConfig {
  std::int64_t max_ahead_of_clock_ns = 200'000'000;
  std::int64_t max_jump_ns = 200'000'000;
  int resync_spectra = 4;
};

enum class TimeVerdict : std::uint8_t {
  kAccepted,
  kResynchronised,  // accepted as the stream's new time (see 3.)
  kAheadOfClock,
  kAheadOfStream,
  kBehindStream,
};
const char* to_string(TimeVerdict v) noexcept;

struct TimeCheck {
  TimeVerdict verdict = TimeVerdict::kAccepted;
  std::int64_t off_ns = 0;  // refused: t - now (clock), t - t_exp (ahead of stream), t - t_ref (behind)
  bool accepted() const noexcept { return verdict == TimeVerdict::kAccepted || verdict == TimeVerdict::kResynchronised; }
};

struct TimeGateCounters {
  std::uint64_t ahead_of_clock = 0;
  std::uint64_t off_stream = 0;  // ahead of or behind the stream's time
  std::uint64_t resyncs = 0;
  std::uint64_t refused() const noexcept { return ahead_of_clock + off_stream; }
};

class StreamTimeGate {
 public:
  // Throws std::invalid_argument for bounds <= 0 or resync_spectra < 1.
  explicit StreamTimeGate(TimeGateConfig config = {});

  TimeCheck check(std::int64_t t_ns, std::int64_t now_ns) noexcept;

  const TimeGateCounters& counters() const noexcept { return counters_; }
  const TimeCheck& last_refusal() const noexcept { return last_refusal_; }
  std::int64_t last_refused_time_ns() const noexcept { return last_refused_t_; }
  bool established() const noexcept { return established_; }
  std::int64_t stream_time_ns() const noexcept { return ref_t_; }
  const TimeGateConfig& config() const noexcept { return config_; }

 private:
  TimeCheck refuse(TimeVerdict v, std::int64_t off, std::int64_t t) noexcept;

  TimeGateConfig config_;
  bool established_ = false;
  std::int64_t ref_t_ = 0, ref_now_ = 0;
  int run_ = 0;  // consecutive consistent refused spectra
  std::int64_t run_t_ = 0, run_now_ = 0;
  TimeCheck last_refusal_;
  std::int64_t last_refused_t_ = 0;
  TimeGateCounters counters_;
};

}  // namespace mao::correlator
