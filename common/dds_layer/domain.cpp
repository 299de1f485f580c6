#include "dds_layer/domain.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "dds_layer/dds_error.hpp"
#include "dds_layer/entity.hpp"

namespace mao::dds_layer {

extern const char* const kEmbeddedLoopbackConfig;

const char* embedded_loopback_config() noexcept { return kEmbeddedLoopbackConfig; }

namespace {
// The configured domain: participants created later on the same domain id
// use its configuration; the last of them deletes it (~Participant).
std::mutex g_lock;
dds_entity_t g_domain = 0;
dds_domainid_t g_domain_id = 0;
int g_participants = 0;
std::string g_config;  // the configured domain's
// The configuration holds a Domain/Security section: a participant that
// cannot be created was then refused by DDS Security (the network part was
// already accepted when the domain was created).
bool g_secured = false;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read DDS configuration file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Whether a configuration (XML text, or Cyclone's comma-separated list of
// file:// URIs and XML fragments) has a Security section.
bool has_security(const std::string& config) {
  if (config.find("<Security") != std::string::npos) return true;
  std::size_t start = 0;
  while (start < config.size()) {
    const std::size_t comma = config.find(',', start);
    std::string item = config.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    start = comma == std::string::npos ? config.size() : comma + 1;
    const auto first = item.find_first_not_of(" \t\n");
    if (first == std::string::npos) continue;
    item.erase(0, first);
    if (item.rfind("file://", 0) == 0) {
      std::ifstream in(item.substr(7));
      std::ostringstream text;
      text << in.rdbuf();
      if (text.str().find("<Security") != std::string::npos) return true;
    }
  }
  return false;
}
}  // namespace

std::string configure_domain(dds_domainid_t domain_id, const std::string& config_file) {
  std::string config;
  std::string description;
  bool from_uri = false;
  if (config_file.find(',') != std::string::npos) {
    // Several files, merged in order as Cyclone merges CYCLONEDDS_URI's
    // (e.g. the host's network configuration, then an identity's Security).
    std::size_t start = 0;
    while (start <= config_file.size()) {
      const std::size_t comma = std::min(config_file.find(',', start), config_file.size());
      const std::string path = config_file.substr(start, comma - start);
      read_file(path);  // names a missing file before Cyclone does
      config += (config.empty() ? "file://" : ",file://") + path;
      start = comma + 1;
    }
    description = "DDS configuration from " + config_file;
  } else if (!config_file.empty()) {
    config = read_file(config_file);
    description = "DDS configuration from " + config_file;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    // Created here rather than with the first participant, so that a bad
    // network configuration fails here and a refused identity there.
    config = uri;
    from_uri = true;
    description = "DDS configuration from CYCLONEDDS_URI=" + std::string(uri);
  } else {
    config = kEmbeddedLoopbackConfig;
    description = "embedded loopback-only DDS configuration (deploy/cyclonedds-loopback.xml)";
  }
  const std::lock_guard lock(g_lock);
  if (g_domain > 0 && g_domain_id == domain_id) {
    // Several services in one process (a composition host, mao-services):
    // the first configured the domain; the others share it.
    if (config != g_config) {
      throw std::runtime_error("DDS domain " + std::to_string(domain_id) +
                               " is configured already in this process with another configuration; " + description +
                               " differs (services in one process share one)");
    }
    return description + ", domain " + std::to_string(domain_id) + " (shared in this process)" +
           (g_secured ? ", DDS Security on" : "");
  }
  const dds_entity_t domain = dds_create_domain(domain_id, config.c_str());
  // From CYCLONEDDS_URI the domain may exist already (a participant created
  // before, or a tool configured twice in one process): it has this configuration.
  if (!(from_uri && domain == DDS_RETCODE_PRECONDITION_NOT_MET)) {
    g_domain = check(domain, "creating DDS domain " + std::to_string(domain_id) + " (" + description + ")");
    g_domain_id = domain_id;
    g_participants = 0;
    g_config = config;
  }
  g_secured = has_security(config);
  return description + ", domain " + std::to_string(domain_id) + (g_secured ? ", DDS Security on" : "");
}

namespace {
dds_entity_t create_participant(dds_domainid_t domain_id) {
  const dds_entity_t p = dds_create_participant(domain_id, nullptr, nullptr);
  if (p < 0 && g_secured) {
    throw DdsError("creating participant: refused by DDS Security: this participant's identity was not accepted "
                   "(its certificate, private key, CA, governance or permissions; Cyclone's log line before this "
                   "one says which)",
                   DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
  }
  return check(p, "creating participant");
}

QosPtr partition_qos(const std::string& partition) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}
}  // namespace

Participant::Participant(dds_domainid_t domain_id, const std::string& telescope_id)
    : Entity(create_participant(domain_id)), domain_id_(domain_id), partition_(telescope_id) {
  if (partition_.empty()) throw std::invalid_argument("a participant needs a telescope id (its DDS partition)");
  const QosPtr qos = partition_qos(partition_);
  publisher_ = Entity(check(dds_create_publisher(get(), qos.get(), nullptr), "creating publisher in partition " + partition_));
  subscriber_ = Entity(check(dds_create_subscriber(get(), qos.get(), nullptr), "creating subscriber in partition " + partition_));
  const std::lock_guard lock(g_lock);  // last: a constructor that threw has no destructor to count down
  if (g_domain > 0 && domain_id == g_domain_id) ++g_participants;
}

Participant::~Participant() {
  if (!*this) return;  // moved from
  publisher_.reset();
  subscriber_.reset();
  reset();
  const std::lock_guard lock(g_lock);
  if (g_domain > 0 && domain_id_ == g_domain_id && --g_participants == 0) {
    dds_delete(g_domain);
    g_domain = 0;
  }
}

}  // namespace mao::dds_layer
