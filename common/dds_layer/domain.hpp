#pragma once
// Which Cyclone DDS configuration a participant uses, in this order:
//  1. an explicit configuration file (a service's --dds-config / dds_config),
//     or several separated by commas, merged in order (the network's, then an
//     identity's DDS Security fragment),
//  2. the CYCLONEDDS_URI environment variable (Cyclone's usual way),
//  3. the loopback-only configuration built into the binary
//     (deploy/cyclonedds-loopback.xml): never multicast by default.

#include <dds/dds.h>

#include <string>

namespace mao::dds_layer {

// Call once per process before creating participants. `config_file` may be
// empty. Returns a one-line description of the choice, for the log. Throws
// DdsError / std::runtime_error when the file cannot be read or the domain
// cannot be created.
std::string configure_domain(dds_domainid_t domain_id, const std::string& config_file);

const char* embedded_loopback_config() noexcept;

}  // namespace mao::dds_layer
