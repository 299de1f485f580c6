#include "dds_layer/builtin_topics.hpp"

#include <cstdio>
#include <utility>

namespace mao::dds_layer {

std::string guid_text(const dds_guid_t& guid) {
  char text[40];
  const auto* v = guid.v;
  std::snprintf(text, sizeof text, "%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x:%02x%02x%02x%02x", v[0],
                v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12], v[13], v[14], v[15]);
  return text;
}

namespace {

std::int64_t ns_or_infinite(dds_duration_t d) { return d == DDS_INFINITY ? kInfinite : d; }

std::string property(const dds_qos_t* qos, const char* name) {
  char* value = nullptr;
  if (!dds_qget_prop(qos, name, &value) || value == nullptr) return {};
  std::string text(value);
  dds_free(value);
  return text;
}

std::string user_data(const dds_qos_t* qos) {
  void* value = nullptr;
  size_t size = 0;
  if (!dds_qget_userdata(qos, &value, &size) || value == nullptr) return {};
  std::string text(static_cast<const char*>(value), size);
  dds_free(value);
  return text;
}

// Reads every alive instance's latest valid sample, on loan.
template <class Sample, class F>
Loan read_alive(dds_entity_t reader, F&& each) {
  constexpr int kMax = 4096;
  std::vector<void*> samples(kMax, nullptr);
  std::vector<dds_sample_info_t> infos(kMax);
  const int n = dds_read_mask(reader, samples.data(), infos.data(), kMax, kMax,
                              DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE);
  if (n < 0) throw DdsError("reading a builtin topic", n);
  for (int i = 0; i < n; ++i) {
    if (infos[static_cast<std::size_t>(i)].valid_data) each(*static_cast<const Sample*>(samples[static_cast<std::size_t>(i)]));
  }
  return Loan(reader, std::move(samples), n);
}

}  // namespace

Loan::~Loan() {
  if (count_ > 0) dds_return_loan(reader_, samples_.data(), count_);
}

Loan::Loan(Loan&& other) noexcept
    : reader_(other.reader_), samples_(std::move(other.samples_)), count_(std::exchange(other.count_, 0)) {}

QosSummary summarize(const dds_qos_t* qos) {
  QosSummary s;
  if (qos == nullptr) return s;
  dds_reliability_kind_t reliability;
  dds_duration_t blocking;
  if (dds_qget_reliability(qos, &reliability, &blocking)) {
    s.reliability = reliability == DDS_RELIABILITY_RELIABLE ? ReliabilityKind::kReliable : ReliabilityKind::kBestEffort;
  }
  dds_durability_kind_t durability;
  if (dds_qget_durability(qos, &durability)) s.durability = static_cast<DurabilityKind>(durability);
  dds_duration_t d;
  if (dds_qget_deadline(qos, &d)) s.deadline_ns = ns_or_infinite(d);
  if (dds_qget_latency_budget(qos, &d)) s.latency_budget_ns = ns_or_infinite(d);
  dds_liveliness_kind_t liveliness;
  if (dds_qget_liveliness(qos, &liveliness, &d)) {
    s.liveliness = static_cast<LivelinessKind>(liveliness);
    s.lease_duration_ns = ns_or_infinite(d);
  }
  dds_ownership_kind_t ownership;
  if (dds_qget_ownership(qos, &ownership)) s.ownership = static_cast<OwnershipKind>(ownership);
  int32_t strength;
  if (dds_qget_ownership_strength(qos, &strength)) s.ownership_strength = strength;
  dds_destination_order_kind_t order;
  if (dds_qget_destination_order(qos, &order)) s.destination_order = static_cast<DestinationOrderKind>(order);
  dds_presentation_access_scope_kind_t scope;
  bool coherent;
  bool ordered;
  if (dds_qget_presentation(qos, &scope, &coherent, &ordered)) {
    s.presentation = static_cast<PresentationScope>(scope);
    s.coherent_access = coherent;
    s.ordered_access = ordered;
  }
  dds_history_kind_t history;
  int32_t depth;
  if (dds_qget_history(qos, &history, &depth)) {
    s.history = history == DDS_HISTORY_KEEP_ALL ? HistoryKind::kKeepAll : HistoryKind::kKeepLast;
    s.history_depth = depth;
  }
  uint32_t n = 0;
  char** names = nullptr;
  if (dds_qget_partition(qos, &n, &names)) {
    for (uint32_t i = 0; i < n; ++i) {
      s.partitions.emplace_back(names[i]);
      dds_free(names[i]);
    }
    dds_free(names);
  }
  s.user_data = user_data(qos);
  dds_data_representation_id_t* ids = nullptr;
  if (dds_qget_data_representation(qos, &n, &ids)) {
    for (uint32_t i = 0; i < n; ++i) s.data_representation.push_back(ids[i]);
    dds_free(ids);
  }
  return s;
}

BuiltinTopics::BuiltinTopics(dds_entity_t participant)
    : participants_(check(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                          "creating a DCPSParticipant reader")),
      publications_(check(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                          "creating a DCPSPublication reader")),
      subscriptions_(check(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr,
                                             nullptr),
                           "creating a DCPSSubscription reader")) {
  dds_guid_t guid;
  check(dds_get_guid(participant, &guid), "reading the participant's GUID");
  own_guid_ = guid_text(guid);
  // Refused (or empty) unless Discovery/EnableTopicDiscoveryEndpoints is set.
  const dds_entity_t topics = dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSTOPIC, nullptr, nullptr);
  if (topics > 0) topics_ = Entity(topics);
}

Discovery BuiltinTopics::snapshot() const {
  Discovery out;
  out.loans.push_back(read_alive<dds_builtintopic_participant_t>(participants_.get(), [&](const auto& p) {
    ParticipantInfo info;
    info.guid = guid_text(p.key);
    info.process_name = property(p.qos, "__ProcessName");
    info.pid = property(p.qos, "__Pid");
    info.host = property(p.qos, "__Hostname");
    info.user_data = user_data(p.qos);
    info.is_self = info.guid == own_guid_;
    out.participants.push_back(std::move(info));
  }));
  for (const auto& [reader, is_writer] : {std::pair{publications_.get(), true}, std::pair{subscriptions_.get(), false}}) {
    out.loans.push_back(read_alive<dds_builtintopic_endpoint_t>(reader, [&, w = is_writer](const auto& e) {
      EndpointInfo info;
      info.is_writer = w;
      info.guid = guid_text(e.key);
      info.participant_guid = guid_text(e.participant_key);
      info.topic = e.topic_name != nullptr ? e.topic_name : "";
      info.type = e.type_name != nullptr ? e.type_name : "";
      info.qos = summarize(e.qos);
      const dds_typeinfo_t* type_info = nullptr;
      if (dds_builtintopic_get_endpoint_type_info(const_cast<dds_builtintopic_endpoint_t*>(&e), &type_info) ==
          DDS_RETCODE_OK) {
        info.type_info = type_info;
      }
      out.endpoints.push_back(std::move(info));
    }));
  }
  if (topics_) {
    out.topic_discovery = true;
    out.loans.push_back(read_alive<dds_builtintopic_topic_t>(topics_.get(), [&](const auto& t) {
      out.topics.push_back({t.topic_name != nullptr ? t.topic_name : "", t.type_name != nullptr ? t.type_name : ""});
    }));
  }
  return out;
}

}  // namespace mao::dds_layer
