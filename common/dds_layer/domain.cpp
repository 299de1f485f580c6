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

Participant::Participant(dds_domainid_t domain_id)
    : Entity(check(dds_create_participant(domain_id, nullptr, nullptr), "creating participant")),
      domain_id_(domain_id) {}

}  // namespace mao::dds_layer
