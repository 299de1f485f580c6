#pragma once
// mao-monitor's bookkeeping, without DDS: per-topic rates and latest values,
// and the end-to-end latencies, over one report interval.
//
// Latencies (seconds):
//  - sensor -> drive: SubreflectorState.command_applied_time_ns minus the
//    source_time_ns of the EplMeasurement whose sequence_number is the state's
//    epl_sequence (a ring of recent EPL samples, sequence -> source time). A
//    state repeats its command's epl_sequence until the next command; each
//    epl_sequence is counted once.
//  - sensor -> telemetry received: receive time minus
//    ControllerTelemetry.source_time_ns (= the EPL sample time).
// Percentiles interpolate linearly between order statistics (numpy's default):
// p-th of sorted x[0..N-1] is x[i] + f (x[i+1] - x[i]) at rank p/100 (N-1) = i + f,
// each x[i] from a stats::LatencyRecorder histogram (fixed memory, whatever the
// interval and rate): within 1/128 (0.78 %) of the exact value; the max exact.

#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "stats/latency.hpp"
#include "mao.h"

namespace mao::monitor {

enum class TopicId : std::size_t {
  kEpl,
  kElevation,
  kHomology,
  kDisturbance,
  kCommand,
  kState,
  kTelemetry,
  kStatus,
  kOperatorCommand,
  kOperatorAck,
  kWeather,
};
inline constexpr std::size_t kTopicCount = 11;
const char* topic_name(TopicId topic) noexcept;  // "mao_epl", ...

// Latency percentiles (common/stats).
using stats::LatencySummary;
using stats::percentile;
using stats::summarize_latencies;

// Samples per second over an interval; 0 for a non-positive interval.
double rate_hz(std::uint64_t samples, double interval_s) noexcept;

// Recent EPL samples: sequence_number -> source_time_ns, the last kSize.
class EplTimeRing {
 public:
  static constexpr std::size_t kSize = 256;
  void add(std::uint64_t sequence, std::int64_t source_time_ns) noexcept;
  std::optional<std::int64_t> find(std::uint64_t sequence) const noexcept;

 private:
  struct Entry {
    std::uint64_t sequence = 0;
    std::int64_t time_ns = 0;
    bool used = false;
  };
  std::array<Entry, kSize> entries_{};
};

struct TopicReport {
  TopicId topic;
  std::uint64_t samples = 0;        // in the interval
  std::uint64_t total = 0;          // since the start
  double rate_hz = 0.0;
  std::optional<std::uint32_t> deadline_misses;  // in the interval; only with a deadline
  std::string latest;               // compact latest values; empty if none yet
};

// A component not heard for kLostAfterHeartbeats of its heartbeat periods
// (heartbeat_s= in its detail), or named lost= by a live one, is LOST: its
// state reads "LOST" and its reason says why (service/roster.hpp). It is
// never dropped from the report. One of the expected components
// (service/expected.hpp) never heard at all is MISSING (lost too).
struct ComponentReport {
  std::string service;
  std::string state;
  std::string reason;
  bool input_late = false;
  double age_s = 0.0;  // NaN: known only from a peer's lost=
  bool lost = false;
};

struct Report {
  double interval_s = 0.0;
  std::array<TopicReport, kTopicCount> topics{};
  LatencySummary epl_to_drive;      // sensor -> command applied
  std::uint64_t unmatched_states = 0;  // state whose epl_sequence is not in the ring
  LatencySummary epl_to_telemetry;  // sensor -> telemetry received here
  std::vector<ComponentReport> components;
  std::vector<std::string> incompatible_qos;  // topics whose writers did not match
};

class MonitorState {
 public:
  // Only samples of `telescope_id` count; `deadline_enabled`: readers request a deadline.
  MonitorState(std::string telescope_id, bool deadline_enabled);

  void on_epl(const mao_msg_EplMeasurement& s, std::int64_t receive_ns);
  void on_elevation(const mao_msg_Elevation& s, std::int64_t receive_ns);
  void on_homology(const mao_msg_HomologyCorrection& s, std::int64_t receive_ns);
  void on_disturbance(const mao_msg_Disturbance& s, std::int64_t receive_ns);
  void on_command(const mao_msg_SubreflectorCommand& s, std::int64_t receive_ns);
  void on_state(const mao_msg_SubreflectorState& s, std::int64_t receive_ns);
  void on_telemetry(const mao_msg_ControllerTelemetry& s, std::int64_t receive_ns);
  void on_status(const mao_msg_ComponentStatus& s, std::int64_t receive_ns);
  void on_operator_command(const mao_msg_OperatorCommand& s, std::int64_t receive_ns);
  void on_operator_ack(const mao_msg_OperatorAck& s, std::int64_t receive_ns);
  void on_weather(const mao_msg_Weather& s, std::int64_t receive_ns);
  // The reader's requested-deadline-missed total_count (cumulative).
  void on_deadline_missed(TopicId topic, std::uint32_t total_count);
  void on_incompatible_qos(TopicId topic);

  // The components that should be there: each one not heard is reported
  // MISSING (service/expected.hpp). Default: none.
  void expect(std::vector<std::string> components) { expected_ = std::move(components); }

  // The interval's report; starts the next interval.
  Report take_report(double interval_s, std::int64_t now_ns);

 private:
  struct Counter {
    std::uint64_t interval = 0;
    std::uint64_t total = 0;
    std::uint32_t deadline_total = 0;
    std::uint32_t deadline_reported = 0;
    bool incompatible = false;
  };
  bool mine(const char* telescope_id) const;
  Counter& count(TopicId topic);
  // A sample of `topic`: counted and kept as the topic's latest, unless it
  // is another telescope's (then false).
  template <class T>
  bool keep(TopicId topic, const T& s);

  std::string telescope_id_;
  bool deadline_enabled_;
  std::array<Counter, kTopicCount> counters_{};
  EplTimeRing epl_times_;
  std::optional<std::uint64_t> last_state_epl_sequence_;
  stats::LatencyRecorder drive_latency_;  // bounded memory, whatever the interval
  stats::LatencyRecorder telemetry_latency_;
  std::uint64_t unmatched_states_ = 0;
  std::map<std::string, mao_msg_ComponentStatus> components_;
  std::vector<std::string> expected_;
  // The latest sample per topic, in TopicId order, formatted only when a
  // report is taken.
  template <class... T>
  using Latest = std::tuple<std::optional<T>...>;
  Latest<mao_msg_EplMeasurement, mao_msg_Elevation, mao_msg_HomologyCorrection, mao_msg_Disturbance,
         mao_msg_SubreflectorCommand, mao_msg_SubreflectorState, mao_msg_ControllerTelemetry,
         mao_msg_ComponentStatus, mao_msg_OperatorCommand, mao_msg_OperatorAck, mao_msg_Weather>
      latest_;
};

// Compact one-line renderings of a sample (lengths in metres, 4 significant digits).
std::string compact(const mao_msg_EplMeasurement& s);
std::string compact(const mao_msg_Elevation& s);
std::string compact(const mao_msg_HomologyCorrection& s);
std::string compact(const mao_msg_Disturbance& s);
std::string compact(const mao_msg_SubreflectorCommand& s);
std::string compact(const mao_msg_SubreflectorState& s);
std::string compact(const mao_msg_ControllerTelemetry& s);
std::string compact(const mao_msg_ComponentStatus& s);
std::string compact(const mao_msg_OperatorCommand& s);
std::string compact(const mao_msg_OperatorAck& s);
std::string compact(const mao_msg_Weather& s);

void print_report(std::ostream& out, const Report& report);

}  // namespace mao::monitor
