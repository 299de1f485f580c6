#pragma once
// A site's hosts as network namespaces for one campaign scenario, so that the
// runner can apply network faults (network-partition, network-bandwidth) to
// a host's link as deploy/run-hosts.sh and the SeveralHosts tests do.
//
// - The constructor generates the site's per-host Cyclone configurations
//   with mao-site (OUT/site/), and makes one namespace per host with
//   deploy/hosts-netns.sh up PREFIX (a veth into a bridge namespace,
//   addresses only inside them); the destructor removes every namespace it
//   made (`down`), also when the scenario failed or was interrupted.
// - wrap() turns a command line into one that runs in the host of that site
//   instance (`ip netns exec PREFIX-<host> env CYCLONEDDS_URI=<its config>`:
//   both exec, so the supervisor's pid is the service's own).
// - Visit enters the operator host's namespace for the runner's own DDS
//   participant (its mao_fault reader), and leaves it on destruction.
// - net() runs hosts-netns.sh partition / rejoin / limit / unlimit.
//
// Needs root and ip(8): without them available() is false and
// skip_reason() says why (the scenario is then SKIPPED).

#include <filesystem>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace mao::campaign {

class SiteHosts {
 public:
  // Throws std::runtime_error naming what failed (mao-site, a namespace).
  SiteHosts(const std::filesystem::path& site_file, const std::filesystem::path& out_dir,
            const std::filesystem::path& bin_dir, const std::filesystem::path& netns_script, std::string prefix);
  ~SiteHosts();
  SiteHosts(const SiteHosts&) = delete;
  SiteHosts& operator=(const SiteHosts&) = delete;

  bool available() const noexcept { return skip_reason_.empty(); }
  const std::string& skip_reason() const noexcept { return skip_reason_; }

  bool has_host(const std::string& host) const { return configs_.count(host) != 0; }
  // The host of a site instance ("controller", "record", ...); throws
  // std::runtime_error when the site does not place it.
  const std::string& host_of(const std::string& instance) const;
  // argv run in the instance's host with that host's configuration.
  std::vector<std::string> wrap(const std::string& instance, const std::vector<std::string>& argv) const;
  std::filesystem::path config_of(const std::string& host) const { return configs_.at(host); }

  // hosts-netns.sh COMMAND PREFIX HOST [ARG]; throws with its output on failure.
  void net(const std::string& command, const std::string& host, const std::string& arg = "") const;

  // The runner's thread in a host's namespace while it lives.
  class Visit {
   public:
    Visit(const SiteHosts& hosts, const std::string& host);
    ~Visit();
    Visit(const Visit&) = delete;
    Visit& operator=(const Visit&) = delete;

   private:
    int home_ = -1;
    std::string uri_;  // CYCLONEDDS_URI before, restored after
  };

 private:
  std::filesystem::path dir_, tsv_, netns_script_, log_dir_;
  std::string prefix_, skip_reason_, ip_, env_;
  std::map<std::string, std::filesystem::path> configs_;  // host -> its cyclonedds.xml
  std::map<std::string, std::string> instance_host_;      // instance -> host
  bool up_ = false;
};

}  // namespace mao::campaign
