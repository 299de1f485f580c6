#include "dds_layer/qos_match.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cstdio>

namespace mao::dds_layer {

const char* to_string(ReliabilityKind v) noexcept {
  return v == ReliabilityKind::kReliable ? "reliable" : "best-effort";
}
const char* to_string(DurabilityKind v) noexcept {
  switch (v) {
    case DurabilityKind::kVolatile: return "volatile";
    case DurabilityKind::kTransientLocal: return "transient-local";
    case DurabilityKind::kTransient: return "transient";
    case DurabilityKind::kPersistent: return "persistent";
  }
  return "?";
}
const char* to_string(LivelinessKind v) noexcept {
  switch (v) {
    case LivelinessKind::kAutomatic: return "automatic";
    case LivelinessKind::kManualByParticipant: return "manual-by-participant";
    case LivelinessKind::kManualByTopic: return "manual-by-topic";
  }
  return "?";
}
const char* to_string(OwnershipKind v) noexcept { return v == OwnershipKind::kExclusive ? "exclusive" : "shared"; }
const char* to_string(DestinationOrderKind v) noexcept {
  return v == DestinationOrderKind::kBySourceTimestamp ? "by-source-timestamp" : "by-reception-timestamp";
}
const char* to_string(PresentationScope v) noexcept {
  switch (v) {
    case PresentationScope::kInstance: return "instance";
    case PresentationScope::kTopic: return "topic";
    case PresentationScope::kGroup: return "group";
  }
  return "?";
}
const char* to_string(HistoryKind v) noexcept { return v == HistoryKind::kKeepAll ? "keep-all" : "keep-last"; }

std::string duration_text(std::int64_t ns) {
  if (ns == kInfinite) return "infinite";
  char text[48];
  if (ns != 0 && ns % 1'000'000'000 != 0 && ns < 1'000'000'000) {
    if (ns % 1'000'000 == 0 || ns >= 1'000'000) {
      std::snprintf(text, sizeof text, "%g ms", static_cast<double>(ns) / 1e6);
    } else {
      std::snprintf(text, sizeof text, "%g us", static_cast<double>(ns) / 1e3);
    }
  } else {
    std::snprintf(text, sizeof text, "%g s", static_cast<double>(ns) / 1e9);
  }
  return text;
}

namespace {

template <class E>
void offered_at_least(std::vector<std::string>& out, const char* policy, E offered, E requested) {
  if (static_cast<int>(offered) < static_cast<int>(requested)) {
    out.push_back(std::string(policy) + ": writer " + to_string(offered) + " < reader " + to_string(requested));
  }
}

void duration_at_most(std::vector<std::string>& out, const char* policy, std::int64_t offered,
                      std::int64_t requested) {
  if (offered > requested) {
    out.push_back(std::string(policy) + ": writer " + duration_text(offered) + " > reader " +
                  duration_text(requested));
  }
}

// XCDR1 when the list is empty (DDS-XTypes 7.6.3.1.1).
std::vector<std::int16_t> representations(const std::vector<std::int16_t>& listed) {
  return listed.empty() ? std::vector<std::int16_t>{0} : listed;
}

std::string list_text(const std::vector<std::string>& names) {
  if (names.empty()) return "\"\"";
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ",") + ("\"" + n + "\"");
  return text;
}

bool name_matches(const std::string& a, const std::string& b) {
  if (a == b) return true;
  return ::fnmatch(a.c_str(), b.c_str(), 0) == 0 || ::fnmatch(b.c_str(), a.c_str(), 0) == 0;
}

}  // namespace

std::vector<std::string> incompatible_policies(const QosSummary& writer, const QosSummary& reader) {
  std::vector<std::string> out;
  offered_at_least(out, "reliability", writer.reliability, reader.reliability);
  offered_at_least(out, "durability", writer.durability, reader.durability);
  duration_at_most(out, "deadline", writer.deadline_ns, reader.deadline_ns);
  duration_at_most(out, "latency_budget", writer.latency_budget_ns, reader.latency_budget_ns);
  offered_at_least(out, "liveliness", writer.liveliness, reader.liveliness);
  if (writer.lease_duration_ns > reader.lease_duration_ns) {
    out.push_back("liveliness: writer lease " + duration_text(writer.lease_duration_ns) + " > reader lease " +
                  duration_text(reader.lease_duration_ns));
  }
  if (writer.ownership != reader.ownership) {
    out.push_back(std::string("ownership: writer ") + to_string(writer.ownership) + " != reader " +
                  to_string(reader.ownership));
  }
  offered_at_least(out, "destination_order", writer.destination_order, reader.destination_order);
  offered_at_least(out, "presentation", writer.presentation, reader.presentation);
  if ((reader.coherent_access && !writer.coherent_access) || (reader.ordered_access && !writer.ordered_access)) {
    out.push_back("presentation: reader requests coherent/ordered access the writer does not offer");
  }
  // A writer uses the first representation it lists; the reader must accept it.
  const auto written = representations(writer.data_representation).front();
  const auto accepted = representations(reader.data_representation);
  if (std::find(accepted.begin(), accepted.end(), written) == accepted.end()) {
    out.push_back("data_representation: writer XCDR" + std::to_string(written == 0 ? 1 : written) +
                  " not accepted by the reader");
  }
  return out;
}

bool partitions_match(const std::vector<std::string>& writer, const std::vector<std::string>& reader) {
  const std::vector<std::string> default_partition{""};
  const auto& w = writer.empty() ? default_partition : writer;
  const auto& r = reader.empty() ? default_partition : reader;
  for (const auto& a : w) {
    for (const auto& b : r) {
      if (name_matches(a, b)) return true;
    }
  }
  return false;
}

MatchVerdict match(const QosSummary& writer, const std::string& writer_type, const QosSummary& reader,
                   const std::string& reader_type) {
  MatchVerdict verdict;
  verdict.reasons = incompatible_policies(writer, reader);
  if (!partitions_match(writer.partitions, reader.partitions)) {
    verdict.reasons.push_back("partition: writer " + list_text(writer.partitions) + ", reader " +
                              list_text(reader.partitions) + " (no common name)");
  }
  if (writer_type != reader_type) {
    verdict.reasons.push_back("type: writer " + writer_type + ", reader " + reader_type);
  }
  verdict.matched = verdict.reasons.empty();
  return verdict;
}

}  // namespace mao::dds_layer
