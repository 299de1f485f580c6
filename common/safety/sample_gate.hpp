#pragma once
// Time and order by principle (pure, standard library): the one gate every
// periodic sample and every command passes before a mao service uses it
// (README, "Safety").
//
// A sample carries its writer's incarnation (random per writer process), a
// sequence number and a source time (ns since the epoch). The gate judges it
// against the RECEIVER's clock `now_ns` and the writer it follows:
//
//   1. freshness: source_time - now > max_future   -> kFromFuture (refused)
//                 now - source_time > max_age      -> kTooOld     (refused)
//   2. writer:    no writer yet                     -> kNewWriter  (accepted)
//                 another incarnation, when the current writer is GONE:
//                 silent (no sample accepted) for longer than takeover_s,
//                 or the evidence says so (its process LOST or shut down,
//                 WriterEvidence::gone), or an operator accepted this one
//                 (WriterEvidence::accepted)      -> kNewWriter  (accepted)
//                 another incarnation otherwise   -> kSecondWriter (refused)
//   3. order, within one incarnation only: sequence and source time both
//      strictly after the last accepted ones, else  -> kNotNewer   (refused)
//   otherwise                                       -> kAccepted
//
// A refused sample changes nothing the next sample is judged against: only an
// accepted one becomes the reference (last sequence, last time, the current
// writer). So one sample from the future, or from a second writer, costs
// exactly that sample and never locks the stream out; a writer whose clock is
// off by more than the skew bound is refused sample by sample (and reported),
// until its clock is right. A pause of the writer shorter than takeover_s
// (a stall, a scheduling hiccup: take-over time is well above jitter, default
// three heartbeats) changes nothing: a second writer that was refused while
// the first was live stays refused until the first is gone or an operator
// accepts it. A restarted writer (new incarnation, sequence from 1 again)
// takes over once the old one is gone: its process LOST or shut down by the
// roster's rule, or silent for takeover_s.
//
// Every verdict is counted. The gate never allocates, throws or logs.

#include <array>
#include <cstdint>
#include <limits>

namespace mao::safety {

struct GateLimits {
  double max_future_s = 0.05;  // clock skew allowed ahead of the receiver, s (> 0 or 0)
  double max_age_s = std::numeric_limits<double>::infinity();  // oldest usable source time, s
  double takeover_s = 1.5;  // a new incarnation takes over after the current one's silence of this, s
};

// What the gate's caller (a service shell) knows about writers, judged at
// now_ns: the gate stays pure. gone: the writer's process is not alive (its
// status LOST by the roster's rule, or it shut down); accepted: an operator
// accepted this writer in place of the current one.
class WriterEvidence {
 public:
  virtual bool gone(std::uint64_t incarnation, std::int64_t now_ns) const noexcept = 0;
  virtual bool accepted(std::uint64_t incarnation, std::int64_t now_ns) const noexcept = 0;

 protected:
  ~WriterEvidence() = default;
};

// Why the last new writer took over.
enum class TakeOver : std::uint8_t { kFirst, kSilent, kGone, kAccepted };

enum class Verdict : std::uint8_t {
  kAccepted,
  kNewWriter,
  kFromFuture,
  kTooOld,
  kNotNewer,
  kSecondWriter,
};
inline constexpr std::size_t kVerdictCount = 6;

// "accepted", "new writer", "from the future", "too old", "not newer",
// "second writer".
const char* to_string(Verdict v) noexcept;
inline bool accepted(Verdict v) noexcept { return v == Verdict::kAccepted || v == Verdict::kNewWriter; }

class SampleGate {
 public:
  // Throws std::invalid_argument naming the limit when a limit is negative,
  // NaN, or takeover_s / max_age is not > 0. evidence (may be null: silence
  // only) outlives the gate.
  explicit SampleGate(GateLimits limits, const WriterEvidence* evidence = nullptr);
  void set_evidence(const WriterEvidence* evidence) noexcept { evidence_ = evidence; }

  Verdict admit(std::uint64_t incarnation, std::uint64_t sequence, std::int64_t source_time_ns,
                std::int64_t now_ns) noexcept;

  // Forget the writer (e.g. when the service is reset): the next sample is
  // judged as a first one.
  void forget() noexcept { have_writer_ = false; }

  const GateLimits& limits() const noexcept { return limits_; }
  bool have_writer() const noexcept { return have_writer_; }
  std::uint64_t writer() const noexcept { return incarnation_; }
  std::uint64_t last_sequence() const noexcept { return sequence_; }
  std::int64_t last_source_time_ns() const noexcept { return source_time_ns_; }
  // How far the last refused-for-time sample was off: source - now, s
  // (positive: ahead of the receiver's clock).
  double last_time_offset_s() const noexcept { return last_offset_s_; }
  // The incarnation of the last sample refused as kSecondWriter.
  std::uint64_t last_second_writer() const noexcept { return second_writer_; }
  // Why the current writer took over.
  TakeOver last_takeover() const noexcept { return takeover_; }
  // Whether a second writer was refused within `window_s` before now_ns.
  bool second_writer_seen_within(double window_s, std::int64_t now_ns) const noexcept;

  std::uint64_t count(Verdict v) const noexcept { return counts_[static_cast<std::size_t>(v)]; }
  std::uint64_t refused() const noexcept;

 private:
  GateLimits limits_;
  const WriterEvidence* evidence_;
  std::int64_t max_future_ns_, max_age_ns_, takeover_ns_;
  TakeOver takeover_ = TakeOver::kFirst;
  bool have_writer_ = false;
  std::uint64_t incarnation_ = 0;
  std::uint64_t sequence_ = 0;
  std::int64_t source_time_ns_ = 0;
  std::int64_t last_accept_now_ns_ = 0;  // receiver's clock at the last accepted sample
  double last_offset_s_ = 0.0;
  bool second_seen_ = false;
  std::uint64_t second_writer_ = 0;
  std::int64_t second_writer_now_ns_ = 0;
  std::array<std::uint64_t, kVerdictCount> counts_{};
};

}  // namespace mao::safety
