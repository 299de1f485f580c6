#pragma once
// mao-spy: a generic inspector of a DDS domain, for any application on it
// (mao's services or not). No application type is compiled in: it learns
// everything from the builtin topics and the type information endpoints send.
//
//   mao-spy list [--json]     participants (process, pid, host), topics and
//                             types, writers and readers with their QoS and
//                             their matched / incompatible peers
//   mao-spy echo TOPIC        the samples of TOPIC as JSON lines, decoded
//                             from the discovered type information alone
//   mao-spy type TOPIC        the type of TOPIC as discovered (JSON)
//
// Exit codes: 0 done; 2 bad argument; 4 topic not found (or no type
// information); 5 DDS could not be set up; 6 the type cannot be rebuilt from
// its type information (Cyclone 0.10.2: dds_create_topic_descriptor refused).

#include <ostream>

#include <nlohmann/json.hpp>

#include "dds_layer/builtin_topics.hpp"

namespace mao::spy {

int run_spy(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

// The listing as JSON (what `list --json` prints), from one snapshot.
// `include_self`: also list the discovering participant.
nlohmann::ordered_json listing(const dds_layer::Discovery& discovery, bool include_self);

// The human table of a listing.
void print_listing(const nlohmann::ordered_json& listing, std::ostream& out);

// The QoS a reader asks for to match every one of `writers` (the lowest
// each RxO policy allows; partitions: theirs).
dds_layer::QosSummary reader_qos_for(const std::vector<const dds_layer::EndpointInfo*>& writers);

}  // namespace mao::spy
