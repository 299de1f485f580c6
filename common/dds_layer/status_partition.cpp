#include "dds_layer/status_partition.hpp"

#include "dds_layer/dds_error.hpp"
#include "dds_layer/qos.hpp"

namespace mao::dds_layer {

std::string status_partition(const std::string& telescope_id, const std::string& service) {
  return telescope_id + ".status." + service;
}

namespace {
QosPtr in_partition(const std::string& partition) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}
}  // namespace

StatusWriter::StatusWriter(const Participant& participant, const Topic& topic, const std::string& service,
                           const dds_qos_t* qos) {
  const std::string partition = status_partition(participant.partition(), service);
  publisher_ = Entity(check(dds_create_publisher(participant.get(), in_partition(partition).get(), nullptr),
                            "creating publisher in partition " + partition));
  writer_ = Entity(check(dds_create_writer(publisher_.get(), topic.get(), qos, nullptr),
                         "creating writer on " + topic.name() + " in partition " + partition));
}

StatusReader::StatusReader(const Participant& participant, const Topic& topic, const dds_qos_t* qos,
                           const dds_listener_t* listener) {
  for (std::size_t i = 0; i < kBatch; ++i) pointers_[i] = &buffer_[i];
  for (const char* service : kStatusServices) {
    auto part = std::make_unique<Part>();
    part->service = service;
    part->partition = status_partition(participant.partition(), service);
    part->subscriber = Entity(check(dds_create_subscriber(participant.get(), in_partition(part->partition).get(), nullptr),
                                    "creating subscriber in partition " + part->partition));
    part->reader = Entity(check(dds_create_reader(part->subscriber.get(), topic.get(), qos, listener),
                                "creating reader on " + topic.name() + " in partition " + part->partition));
    parts_.push_back(std::move(part));
  }
}

void StatusReader::refuse(const Part& part, const mao_msg_ComponentStatus& s) {
  ++refusals_;
  std::string named(s.service, strnlen(s.service, sizeof s.service));
  last_refusal_ = "mao_status from partition " + part.partition + " names service '" + named + "' (host " +
                  std::string(s.host, strnlen(s.host, sizeof s.host)) + ", pid " + std::to_string(s.pid) +
                  "): not accepted, a service's status is accepted only from its own partition";
  if (on_refused_) on_refused_(last_refusal_, refusals_);
}

dds_entity_t StatusReader::get(const std::string& service) const noexcept {
  for (const auto& part : parts_) {
    if (part->service == service) return part->reader.get();
  }
  return 0;
}

}  // namespace mao::dds_layer
