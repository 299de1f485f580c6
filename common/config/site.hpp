#pragma once
// A site: the hosts of one telescope's installation, and which service or
// tool instance runs on which host (deploy/sites/*.toml, see
// deploy/sites/nobeyama45m.toml for every key). From it, `mao-site generate`
// writes each host's Cyclone DDS configuration and each instance's systemd
// environment file (generate_site below).
//
// Strict, like the profiles: unknown keys, an unknown host or kind, a
// duplicate host name, address or instance name, a host running nothing, a
// loop role (controller, actuator, sensor-bridge, homology) on no host or
// twice without `standby`, an argument the site owns (--domain, --telescope,
// --profile, --dds-config) or one the environment file cannot carry (white
// space, quotes) are ConfigErrors naming the file, key and value.
//
// A host with `compose = true` runs its services (the kinds mao-services
// composes) in one process: one mao-services instance "<host>-services",
// each service its own DDS participant with exactly the arguments its own
// unit would have had (README, "How a service is built"). Refused by name:
// such a host with no composable service or two of one kind, an instance
// already named "<host>-services", and composing under DDS Security (one
// process has one identity, and each service's status is bound to its own).

#include <string>
#include <vector>

#include "config/config_error.hpp"

namespace mao::config {

struct SiteHost {
  std::string name;       // [a-z0-9-]+
  std::string interface;  // the one network interface DDS uses on it
  std::string address;    // its IPv4 address on that interface
  bool compose = false;   // its composable services run in one mao-services process
};

// What one kind of instance is: the binary, how many DDS participants it
// makes, which of the site's common options it takes.
struct InstanceKind {
  const char* kind;         // "controller"
  const char* binary;       // "mao-controller"
  int participants;         // DDS participants one instance makes (0: no DDS)
  bool takes_profile;       // --profile
  bool loop_role;           // one live instance per site (hot standby aside)
  bool daemon;              // runs under systemd (mao-<kind>@.service); else a tool for a shell
  bool composable;          // mao-services can run it beside others in one process
};
const std::vector<InstanceKind>& instance_kinds();

struct SiteInstance {
  std::string name;  // unique in the site; the systemd instance (%i)
  std::string identity;  // its DDS Security identity (CN=<identity>, security/<identity>.xml); the name unless given
  std::string kind;  // one of instance_kinds()
  std::string host;  // a SiteHost name
  std::string profile;  // the site's unless given
  bool standby = false;  // --standby: a hot standby of a loop role
  std::vector<std::string> args;  // after ${address:HOST} substitution
  const InstanceKind* info = nullptr;
};

struct Site {
  std::string source;     // the file it came from
  std::string name;
  std::string telescope;  // the telescope id every instance gets (--telescope)
  int domain = 0;         // DDS domain id (--domain)
  std::string profile;    // the telescope profile (--profile), name or path on the hosts
  bool multicast = false; // allow_multicast: SPDP and data over multicast on the site's interfaces
  bool security = false;  // every DDS instance also loads security/<instance>.xml
  int spare_participants = 4;  // per host, for maoctl runs and ad-hoc tools
  std::vector<SiteHost> hosts;
  std::vector<SiteInstance> instances;

  const SiteHost& host(const std::string& host_name) const;  // exists (checked at load)
  // DDS participants the instances placed on `host` make.
  int participants_on(const std::string& host) const;
  // The instances a compose host runs in its one mao-services process (in
  // the file's order); empty for a host that does not compose.
  std::vector<const SiteInstance*> composed_on(const SiteHost& host) const;
  // Discovery/MaxAutoParticipantIndex for every host: room for the busiest
  // host's participants plus the spares. The same on every host, because a
  // host probes its peers' discovery ports for indices up to its own maximum.
  int max_auto_participant_index() const;
  // The components that publish a status (every service the ServiceShell
  // runs: the composable kinds), by kind, sorted, each once: what maoctl and
  // mao-monitor expect to hear on this site (service/expected.hpp). mao-site
  // gives it to the maoctl and monitor instances as --expect.
  std::vector<std::string> status_components() const;
};

Site load_site(const std::string& path);
Site parse_site(const std::string& text, const std::string& source);

struct GeneratedFile {
  std::string path;  // relative to the output directory
  std::string text;
};

// The files for every host, relative to the output directory:
//   hosts.tsv                         name, interface, address, participants (one host a line)
//   <host>/cyclonedds.xml             that interface only, unicast peers = every host's address
//   <host>/instances/<instance>.env   MAO_BINARY, CYCLONEDDS_URI, MAO_ARGS (systemd EnvironmentFile)
//   <host>/units.txt                  the systemd units to enable there (mao-<kind>@<instance>.service)
// On a compose host the composed instances get no file and no unit of their
// own: <host>/instances/<host>-services.env runs them all
// (mao-services --run A,B --for A <A's MAO_ARGS> --for B <B's MAO_ARGS>), and
// units.txt names mao-services@<host>-services.service.
// `etc` is where <host>/ is installed on that host ("/etc/mao"; "{host}"
// in it is replaced by the host's name, for a test that keeps every host's
// files side by side). With security on, CYCLONEDDS_URI also lists
// <etc>/security/<identity>.xml (mao-keystore's fragment: Domain/Security only).
std::vector<GeneratedFile> generate_site(const Site& site, const std::string& etc = "/etc/mao");

std::string cyclone_config_xml(const Site& site, const SiteHost& host);
std::string instance_environment(const Site& site, const SiteInstance& instance, const std::string& etc);
// The environment file of a compose host's mao-services instance.
std::string composed_environment(const Site& site, const SiteHost& host, const std::string& etc);
std::string composed_instance_name(const SiteHost& host);  // "<host>-services"

}  // namespace mao::config
