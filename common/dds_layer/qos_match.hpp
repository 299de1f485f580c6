#pragma once
// The QoS of a discovered endpoint as plain values, and the DDS
// request-versus-offered (RxO) rules that decide whether a writer and a
// reader of one topic match. Pure (std only): dds_layer/builtin_topics.hpp
// fills a QosSummary from a dds_qos_t; mao-spy uses these rules to say which
// discovered writers and readers match and, when they do not, which policy
// is incompatible (DDS 1.4, 2.2.3 "Supported QoS", the RxO column).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mao::dds_layer {

// Ordered as the RxO rules compare them (offered >= requested).
enum class ReliabilityKind { kBestEffort = 0, kReliable = 1 };
enum class DurabilityKind { kVolatile = 0, kTransientLocal = 1, kTransient = 2, kPersistent = 3 };
enum class LivelinessKind { kAutomatic = 0, kManualByParticipant = 1, kManualByTopic = 2 };
enum class OwnershipKind { kShared = 0, kExclusive = 1 };
enum class DestinationOrderKind { kByReceptionTimestamp = 0, kBySourceTimestamp = 1 };
enum class PresentationScope { kInstance = 0, kTopic = 1, kGroup = 2 };
enum class HistoryKind { kKeepLast = 0, kKeepAll = 1 };

// Durations in nanoseconds; kInfinite for "no deadline" / infinite lease.
inline constexpr std::int64_t kInfinite = INT64_MAX;

struct QosSummary {
  ReliabilityKind reliability = ReliabilityKind::kBestEffort;
  DurabilityKind durability = DurabilityKind::kVolatile;
  std::int64_t deadline_ns = kInfinite;
  std::int64_t latency_budget_ns = 0;
  LivelinessKind liveliness = LivelinessKind::kAutomatic;
  std::int64_t lease_duration_ns = kInfinite;
  OwnershipKind ownership = OwnershipKind::kShared;
  std::int32_t ownership_strength = 0;
  DestinationOrderKind destination_order = DestinationOrderKind::kByReceptionTimestamp;
  PresentationScope presentation = PresentationScope::kInstance;
  bool coherent_access = false;
  bool ordered_access = false;
  HistoryKind history = HistoryKind::kKeepLast;
  std::int32_t history_depth = 1;
  std::vector<std::string> partitions;  // empty: the default partition ""
  std::string user_data;                // as received (bytes; mao's tags are text)
  // Data representation ids (0 XCDR1, 2 XCDR2); empty: not sent (XCDR1 implied).
  std::vector<std::int16_t> data_representation;
};

const char* to_string(ReliabilityKind v) noexcept;       // "reliable", ...
const char* to_string(DurabilityKind v) noexcept;        // "transient-local", ...
const char* to_string(LivelinessKind v) noexcept;
const char* to_string(OwnershipKind v) noexcept;
const char* to_string(DestinationOrderKind v) noexcept;
const char* to_string(PresentationScope v) noexcept;
const char* to_string(HistoryKind v) noexcept;

// The policies (by their DDS names: "reliability", "durability", "deadline",
// "latency_budget", "liveliness", "ownership", "destination_order",
// "presentation", "data_representation") on which `writer` offers less than
// `reader` requests, each with the two values, e.g.
// "reliability: writer best-effort < reader reliable". Empty: compatible.
std::vector<std::string> incompatible_policies(const QosSummary& writer, const QosSummary& reader);

// Whether the writer's and the reader's partitions have one name in common
// (an empty list is the default partition ""; names may use fnmatch
// wildcards on either side, not on both, as DDS says).
bool partitions_match(const std::vector<std::string>& writer, const std::vector<std::string>& reader);

// How a writer and a reader of the same topic stand.
struct MatchVerdict {
  bool matched = false;                // what the RxO and partition rules say
  std::vector<std::string> reasons;    // why not: incompatible policies, "partition: ...", "type: ..."
};

// `writer_type` / `reader_type`: the type names the two endpoints gave.
MatchVerdict match(const QosSummary& writer, const std::string& writer_type, const QosSummary& reader,
                   const std::string& reader_type);

// "1.5 s", "20 ms", "infinite" (for tables).
std::string duration_text(std::int64_t ns);

}  // namespace mao::dds_layer
