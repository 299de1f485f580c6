#pragma once
// Typed access to Cyclone's builtin topics (DCPSParticipant, DCPSPublication,
// DCPSSubscription and, when topic discovery is enabled in the configuration,
// DCPSTopic): what a participant has discovered on its domain, as plain C++
// values. For generic tools (mao-spy); it knows nothing of mao's types.
//
// Cyclone 0.10.2 puts the process name, pid and host name of every
// participant in its QoS as the properties "__ProcessName", "__Pid" and
// "__Hostname" (propagated in discovery); USER_DATA carries whatever the
// application put there (mao's service shell: endpoint_tag.hpp).

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <vector>

#include "dds_layer/entity.hpp"
#include "dds_layer/qos_match.hpp"

namespace mao::dds_layer {

// "0110d3a1:5b0c27e4:2a8f0000:000001c1" (the four 32-bit words, hex).
std::string guid_text(const dds_guid_t& guid);

// The policies of `qos` that RxO matching and operators care about.
QosSummary summarize(const dds_qos_t* qos);

struct ParticipantInfo {
  std::string guid;
  std::string process_name;  // "" when the participant did not send one
  std::string host;
  std::string pid;
  std::string user_data;
  bool is_self = false;  // the discovering participant itself
};

struct EndpointInfo {
  bool is_writer = false;
  std::string guid;
  std::string participant_guid;
  std::string topic;
  std::string type;
  QosSummary qos;
  // The type information it sent (XTypes TypeInformation), or nullptr.
  // Points into the snapshot that holds this endpoint: valid while it lives.
  const dds_typeinfo_t* type_info = nullptr;
};

struct TopicInfo {
  std::string name;
  std::string type;
};

// Samples loaned from a builtin-topic reader, returned on destruction.
class Loan {
 public:
  Loan(dds_entity_t reader, std::vector<void*> samples, int count) noexcept
      : reader_(reader), samples_(std::move(samples)), count_(count) {}
  ~Loan();
  Loan(Loan&& other) noexcept;
  Loan& operator=(Loan&&) = delete;
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;

 private:
  dds_entity_t reader_;
  std::vector<void*> samples_;
  int count_;
};

// What one participant had discovered at the time of the snapshot (alive
// instances only). Move-only: it holds the loans its type_info points into.
struct Discovery {
  std::vector<ParticipantInfo> participants;
  std::vector<EndpointInfo> endpoints;  // writers and readers, own ones included
  std::vector<TopicInfo> topics;        // from DCPSTopic; empty when topic discovery is off
  bool topic_discovery = false;         // whether DCPSTopic could be read
  std::vector<Loan> loans;
};

// Readers of the builtin topics on `participant` (a participant handle: a
// generic tool's participant is in no application partition), created at
// once so discovery data accumulates from then on.
class BuiltinTopics {
 public:
  explicit BuiltinTopics(dds_entity_t participant);
  Discovery snapshot() const;
  const std::string& own_guid() const noexcept { return own_guid_; }

 private:
  std::string own_guid_;
  Entity participants_;
  Entity publications_;
  Entity subscriptions_;
  Entity topics_;  // not created when topic discovery is disabled
};

}  // namespace mao::dds_layer
