#include "dds_layer/domain.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "dds_layer/dds_error.hpp"
#include "dds_layer/entity.hpp"

namespace mao::dds_layer {

extern const char* const kEmbeddedLoopbackConfig;

const char* embedded_loopback_config() noexcept { return kEmbeddedLoopbackConfig; }

namespace {
// The domain entity lives as long as the process: participants created later
// on the same domain id use its configuration.
dds_entity_t g_domain = 0;
}  // namespace

std::string configure_domain(dds_domainid_t domain_id, const std::string& config_file) {
  std::string config;
  std::string description;
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    if (!in) throw std::runtime_error("cannot read DDS configuration file " + config_file);
    std::ostringstream text;
    text << in.rdbuf();
    config = text.str();
    description = "DDS configuration from " + config_file;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    return "DDS configuration from CYCLONEDDS_URI=" + std::string(uri) + ", domain " +
           std::to_string(domain_id);
  } else {
    config = kEmbeddedLoopbackConfig;
    description = "embedded loopback-only DDS configuration (deploy/cyclonedds-loopback.xml)";
  }
  g_domain = check(dds_create_domain(domain_id, config.c_str()),
                   "creating DDS domain " + std::to_string(domain_id));
  return description + ", domain " + std::to_string(domain_id);
}

namespace {
QosPtr partition_qos(const std::string& partition) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}
}  // namespace

Participant::Participant(dds_domainid_t domain_id, const std::string& telescope_id)
    : Entity(check(dds_create_participant(domain_id, nullptr, nullptr), "creating participant")),
      domain_id_(domain_id),
      partition_(telescope_id) {
  if (partition_.empty()) throw std::invalid_argument("a participant needs a telescope id (its DDS partition)");
  const QosPtr qos = partition_qos(partition_);
  publisher_ = Entity(check(dds_create_publisher(get(), qos.get(), nullptr), "creating publisher in partition " + partition_));
  subscriber_ = Entity(check(dds_create_subscriber(get(), qos.get(), nullptr), "creating subscriber in partition " + partition_));
}

}  // namespace mao::dds_layer
