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

// Call before creating participants (`config_file` may be empty); returns a
// line for the log; throws naming a file unread, a domain not created, or one
// configured in this process with another configuration. A domain never
// configured is configured as ("") by its first participant (domain.cpp).
std::string configure_domain(dds_domainid_t domain_id, const std::string& config_file);

const char* embedded_loopback_config() noexcept;

}  // namespace mao::dds_layer
