#include "dds_layer/domain.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "dds_layer/dds_error.hpp"
#include "dds_layer/entity.hpp"

namespace mao::dds_layer {

extern const char* const kEmbeddedLoopbackConfig;

const char* embedded_loopback_config() noexcept { return kEmbeddedLoopbackConfig; }

namespace {
// The domains configured in this process, by id. A domain is created with
// its configuration by configure_domain (or by the first participant on an
// id never configured: as configure_domain(id, "")); its last participant
// deletes it (~Participant), and a participant made after that re-creates it
// from the same configuration. So no participant of this process ever runs
// on Cyclone's built-in default (multicast discovery on every interface):
// not one made without configure_domain, nor one made after the last other
// participant went (in a composition host, a service that failed at start
// while another was still starting).
struct ConfiguredDomain {
  std::string config;       // as given to dds_create_domain
  std::string description;  // for the log
  bool from_uri = false;    // config is CYCLONEDDS_URI's
  bool secured = false;     // config holds a Domain/Security section
  dds_entity_t entity = 0;  // > 0 while it exists and is ours to delete
  // Created by Cyclone before configure_domain, from CYCLONEDDS_URI (a
  // participant made directly with the C API): it has this configuration,
  // and is not ours to delete.
  bool external = false;
  int participants = 0;     // this process's Participants on it
};
std::mutex g_lock;
std::map<dds_domainid_t, ConfiguredDomain> g_domains;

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

namespace {

// The configuration configure_domain(.., config_file) chooses (domain.hpp).
ConfiguredDomain resolve(const std::string& config_file) {
  ConfiguredDomain d;
  if (config_file.find(',') != std::string::npos) {
    // Several files, merged in order as Cyclone merges CYCLONEDDS_URI's
    // (e.g. the host's network configuration, then an identity's Security).
    std::size_t start = 0;
    while (start <= config_file.size()) {
      const std::size_t comma = std::min(config_file.find(',', start), config_file.size());
      const std::string path = config_file.substr(start, comma - start);
      read_file(path);  // names a missing file before Cyclone does
      d.config += (d.config.empty() ? "file://" : ",file://") + path;
      start = comma + 1;
    }
    d.description = "DDS configuration from " + config_file;
  } else if (!config_file.empty()) {
    d.config = read_file(config_file);
    d.description = "DDS configuration from " + config_file;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    // Created here rather than with the first participant, so that a bad
    // network configuration fails here and a refused identity there.
    d.config = uri;
    d.from_uri = true;
    d.description = "DDS configuration from CYCLONEDDS_URI=" + std::string(uri);
  } else {
    d.config = kEmbeddedLoopbackConfig;
    d.description = "embedded loopback-only DDS configuration (deploy/cyclonedds-loopback.xml)";
  }
  d.secured = has_security(d.config);
  return d;
}

// Under g_lock: the domain exists with its configuration (created, or
// re-created after its last participant deleted it).
void ensure_exists(dds_domainid_t domain_id, ConfiguredDomain& d) {
  if (d.entity > 0 || d.external) return;
  const dds_entity_t domain = dds_create_domain(domain_id, d.config.c_str());
  if (d.from_uri && domain == DDS_RETCODE_PRECONDITION_NOT_MET) {
    d.external = true;
    return;
  }
  d.entity = check(domain, "creating DDS domain " + std::to_string(domain_id) + " (" + d.description + ")");
}

std::string describe(dds_domainid_t domain_id, const ConfiguredDomain& d, bool shared) {
  return d.description + ", domain " + std::to_string(domain_id) + (shared ? " (shared in this process)" : "") +
         (d.secured ? ", DDS Security on" : "");
}

// Under g_lock: the domain's entry, configured as configure_domain(.., "")
// if this process has not configured it.
ConfiguredDomain& configured(dds_domainid_t domain_id) {
  auto it = g_domains.find(domain_id);
  if (it == g_domains.end()) it = g_domains.emplace(domain_id, resolve("")).first;
  return it->second;
}

}  // namespace

std::string configure_domain(dds_domainid_t domain_id, const std::string& config_file) {
  ConfiguredDomain wanted = resolve(config_file);
  const std::lock_guard lock(g_lock);
  const auto it = g_domains.find(domain_id);
  if (it != g_domains.end() && (it->second.entity > 0 || it->second.external)) {
    // Several services in one process (a composition host, mao-services),
    // or a tool configured twice: the first configured the domain; the
    // others share it, with the same configuration only.
    if (wanted.config != it->second.config) {
      throw std::runtime_error("DDS domain " + std::to_string(domain_id) +
                               " is configured already in this process with another configuration; " +
                               wanted.description + " differs (services in one process share one)");
    }
    return describe(domain_id, it->second, true);
  }
  // New, or deleted by its last participant: (re)configured as asked.
  ensure_exists(domain_id, wanted);
  ConfiguredDomain& d = g_domains[domain_id];
  const int participants = d.participants;
  d = std::move(wanted);
  d.participants = participants;
  return describe(domain_id, d, false);
}

namespace {
// Under g_lock: a participant on the configured domain (configure_domain;
// re-created if its last participant deleted it), counted.
dds_entity_t create_participant(dds_domainid_t domain_id) {
  const std::lock_guard lock(g_lock);
  ConfiguredDomain& d = configured(domain_id);
  ensure_exists(domain_id, d);
  const dds_entity_t p = dds_create_participant(domain_id, nullptr, nullptr);
  if (p < 0 && d.secured) {
    throw DdsError("creating participant: refused by DDS Security: this participant's identity was not accepted "
                   "(its certificate, private key, CA, governance or permissions; Cyclone's log line before this "
                   "one says which)",
                   DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
  }
  check(p, "creating participant");
  ++d.participants;
  return p;
}

// A participant on the domain is gone: the last deletes the domain (its
// configuration is kept, to re-create it for the next).
void release_participant(dds_domainid_t domain_id) noexcept {
  const std::lock_guard lock(g_lock);
  const auto it = g_domains.find(domain_id);
  if (it == g_domains.end()) return;
  ConfiguredDomain& d = it->second;
  if (--d.participants == 0 && d.entity > 0) {
    dds_delete(d.entity);
    d.entity = 0;
  }
}
QosPtr partition_qos(const std::string& partition) {
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}
}  // namespace

DomainParticipant::DomainParticipant(dds_domainid_t domain_id)
    : Entity(create_participant(domain_id)), domain_id_(domain_id) {}

DomainParticipant::~DomainParticipant() {
  if (!*this) return;  // moved from
  reset();
  release_participant(domain_id_);
}

Participant::Participant(dds_domainid_t domain_id, const std::string& telescope_id)
    : DomainParticipant(domain_id), partition_(telescope_id) {
  // A throw here runs ~DomainParticipant (the base is constructed), which
  // deletes the participant and counts it down.
  if (partition_.empty()) throw std::invalid_argument("a participant needs a telescope id (its DDS partition)");
  const QosPtr qos = partition_qos(partition_);
  publisher_ =
      Entity(check(dds_create_publisher(get(), qos.get(), nullptr), "creating publisher in partition " + partition_));
  subscriber_ =
      Entity(check(dds_create_subscriber(get(), qos.get(), nullptr), "creating subscriber in partition " + partition_));
}

}  // namespace mao::dds_layer
