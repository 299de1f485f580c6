#include "dds_layer/status_partition.hpp"

namespace mao::dds_layer {

std::string status_partition(const std::string& telescope_id, const std::string& service) {
  return telescope_id + ".status." + service;
}

namespace {
QosPtr copy_of(const QosPtr& qos) {
  QosPtr copy(dds_create_qos(), &dds_delete_qos);
  dds_copy_qos(copy.get(), qos.get());
  return copy;
}
}  // namespace

StatusWriter::StatusWriter(const Participant& participant, const std::string& service, QosPtr qos)
    : writer_(participant, std::move(qos), Partition{status_partition(participant.partition(), service)}) {}

StatusReader::StatusReader(const Participant& participant, QosPtr qos) {
  for (const char* service : kStatusServices) {
    auto part = std::make_unique<Part>();
    part->service = service;
    part->reader = std::make_unique<Reader<Sample, 8>>(participant, copy_of(qos),
                                                       Partition{status_partition(participant.partition(), service)});
    parts_.push_back(std::move(part));
  }
}

StatusReader::StatusReader(const Context& context, ReaderOn<Sample> on, QosPtr qos, OnRefused on_refused)
    : on_(std::move(on)), on_refused_(std::move(on_refused)) {
  for (const char* service : kStatusServices) {
    auto part = std::make_unique<Part>();
    part->service = service;
    const Part* p = part.get();
    ReaderOn<Sample> filtered{.sample =
                                  [this, p](const Sample& s) {
                                    if (!names(s, p->service)) {
                                      refuse(*p, s);
                                      return;
                                    }
                                    accepted_ = true;
                                    if (on_.sample) on_.sample(s);
                                  },
                              .taken =
                                  [this] {
                                    if (std::exchange(accepted_, false) && on_.taken) on_.taken();
                                  },
                              .deadline_missed = on_.deadline_missed,
                              // Every other service's status writer is in a partition this
                              // part does not read: Cyclone reports that as an incompatible
                              // PARTITION policy. By design here, so not passed on.
                              .incompatible_qos =
                                  [this](std::uint32_t policy) {
                                    if (policy != DDS_PARTITION_QOS_POLICY_ID && on_.incompatible_qos) {
                                      on_.incompatible_qos(policy);
                                    }
                                  },
                              .matched = on_.matched,
                              .liveliness = on_.liveliness};
    part->reader = std::make_unique<Reader<Sample, 8>>(
        context, std::move(filtered), copy_of(qos),
        Partition{status_partition(context.participant().partition(), service)});
    parts_.push_back(std::move(part));
  }
}

void StatusReader::refuse(const Part& part, const mao_msg_ComponentStatus& s) {
  ++refusals_;
  std::string named(s.service, strnlen(s.service, sizeof s.service));
  last_refusal_ = "mao_status from partition " + part.partition() + " names service '" + named + "' (host " +
                  std::string(s.host, strnlen(s.host, sizeof s.host)) + ", pid " + std::to_string(s.pid) +
                  "): not accepted, a service's status is accepted only from its own partition";
  if (on_refused_) on_refused_(last_refusal_, refusals_);
}

dds_entity_t StatusReader::get(const std::string& service) const noexcept {
  for (const auto& part : parts_) {
    if (part->service == service) return part->reader->get();
  }
  return 0;
}

}  // namespace mao::dds_layer
