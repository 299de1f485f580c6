#pragma once
// The receiver's backlog rule: data that can only make a stale EPL period are
// dropped unprocessed, so a receiver that fell behind (a host stall, a busy
// core) resumes on fresh spectra instead of working through its socket
// buffer's backlog at full cost and judging every period stale.
//
// A period [s, e) is stale (not published) when it is completed more than
// `stale_after_ns` after its end e (the correlator source's rule). A datagram
// of sample time t belongs to the period whose end is e(t); it cannot be
// completed before now, so if now - e(t) > stale_after_ns its period is
// already stale, whatever else arrives: it is useless.
//
//  - keeping: a useless datagram starts a backlog (dropping);
//  - dropping: every datagram is dropped until one is fresh again:
//    now - t <= resume_age_ns (a fraction of the stale bound, so the periods
//    after the backlog are completed well within it, not just on its edge).
// A datagram stamped far behind the stream's own time (before
// `stream_floor_ns`, e.g. a replayed or corrupt time) is not backlog: it is
// left to the stream time gate, which refuses and counts it as such.
//
// Every dropped datagram is counted; last_dropped_ns() is the newest sample
// time dropped, so the caller can withhold a period that lost data to the
// drop (it may miss its first spectra). check() does not allocate, throw or
// log.

#include <cstdint>
#include <limits>

namespace mao::correlator {

struct BacklogGateConfig {
  std::int64_t stale_after_ns = 200'000'000;  // the source's stale bound
  std::int64_t resume_age_ns = 100'000'000;   // (0, stale_after_ns]: age at which dropping stops
  std::int64_t period_ns = 100'000'000;       // the EPL period grid ...
  std::int64_t period_origin_ns = 0;          // ... [origin + k period, origin + (k+1) period)
};

struct BacklogCounters {
  std::uint64_t dropped = 0;    // datagrams dropped, in all
  std::uint64_t backlogs = 0;   // times dropping began
};

class BacklogGate {
 public:
  // Throws std::invalid_argument naming the bad setting.
  explicit BacklogGate(BacklogGateConfig config);

  // True: drop the datagram of sample time t_ns received at now_ns (UTC ns).
  // stream_floor_ns: times before it are not backlog (see above); pass
  // std::numeric_limits<std::int64_t>::min() when the stream has no time yet.
  bool drop(std::int64_t t_ns, std::int64_t now_ns,
            std::int64_t stream_floor_ns = std::numeric_limits<std::int64_t>::min()) noexcept;

  bool dropping() const noexcept { return dropping_; }
  const BacklogCounters& counters() const noexcept { return counters_; }
  // Newest sample time dropped (INT64_MIN: none yet).
  std::int64_t last_dropped_ns() const noexcept { return last_dropped_ns_; }
  // Age (now - t) of the last datagram dropped, ns.
  std::int64_t last_dropped_age_ns() const noexcept { return last_dropped_age_ns_; }
  // End of the period holding t.
  std::int64_t period_end_ns(std::int64_t t_ns) const noexcept;
  const BacklogGateConfig& config() const noexcept { return config_; }

 private:
  BacklogGateConfig config_;
  bool dropping_ = false;
  std::int64_t last_dropped_ns_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t last_dropped_age_ns_ = 0;
  BacklogCounters counters_;
};

}  // namespace mao::correlator
