// mao-site: a site description (deploy/sites/*.toml) -> each host's Cyclone
// DDS configuration and each instance's systemd environment file.
//
//   mao-site check SITE                       validate, print the hosts and who runs where
//   mao-site generate SITE --out DIR [--etc /etc/mao] [--domain N]
//
// DIR/<host>/ is what goes to /etc/mao on that host (cyclonedds.xml,
// instances/<instance>.env, units.txt); DIR/hosts.tsv lists the hosts. A
// host with compose = true gets one instances/<host>-services.env that runs
// its services in one mao-services process (config/site.hpp).
// --etc is the directory the environment files name (default /etc/mao;
// "{host}" is replaced by the host's name, e.g. --etc DIR/{host} to run
// every host's instances from DIR on one machine).
// --domain replaces the site's DDS domain id in every file written (two runs
// of one site side by side, e.g. deploy/run-hosts.sh --domain).
//
// Exit codes: 0 success, 2 bad argument or site (the message names the
// file, key and value), 3 output could not be written.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli/number_option.hpp"
#include "config/site.hpp"

namespace {

namespace fs = std::filesystem;
using mao::config::Site;

void print_site(const Site& site) {
  std::cout << "site " << site.name << ": telescope " << site.telescope << ", domain " << site.domain << ", profile "
            << site.profile << ", multicast " << (site.multicast ? "allowed" : "off") << ", security "
            << (site.security ? "on" : "off") << ", MaxAutoParticipantIndex " << site.max_auto_participant_index() << '\n';
  for (const auto& h : site.hosts) {
    std::cout << "host " << h.name << " " << h.interface << " " << h.address << ":";
    for (const auto& i : site.instances) {
      if (i.host == h.name) std::cout << ' ' << i.name << (i.name == i.kind ? "" : "(" + i.kind + ")") << (i.standby ? "[standby]" : "");
    }
    std::string composed;
    for (const auto* i : site.composed_on(h)) composed += (composed.empty() ? "" : ",") + i->name;
    if (!composed.empty()) std::cout << "; " << composed << " in one process: mao-services@" << mao::config::composed_instance_name(h);
    std::cout << '\n';
  }
}

int write_files(const Site& site, const fs::path& out, const std::string& etc) {
  for (const auto& f : mao::config::generate_site(site, etc)) {
    const fs::path path = out / f.path;
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file << f.text;
    file.close();
    if (ec || !file) {
      std::cerr << "mao-site: cannot write " << path.string() << '\n';
      return 3;
    }
  }
  std::cout << "wrote " << out.string() << "/{hosts.tsv," << "<host>/cyclonedds.xml,<host>/instances/*.env,<host>/units.txt}\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mao-site: a site description -> per-host Cyclone DDS configurations and instance environment files"};
  app.require_subcommand(1);
  std::string site_path, out, etc = "/etc/mao";
  int domain = 0;
  auto* check = app.add_subcommand("check", "validate a site and print who runs where");
  check->add_option("site", site_path, "site file (.toml)")->required();
  auto* generate = app.add_subcommand("generate", "write every host's files");
  generate->add_option("site", site_path, "site file (.toml)")->required();
  generate->add_option("--out", out, "output directory")->required();
  generate->add_option("--etc", etc, "where the host's files are installed ({host}: the host's name)")->capture_default_str();
  auto* domain_option = mao::cli::number_option(*generate, "--domain", domain, "DDS domain id instead of the site's",
                                                {.min = 0, .max = mao::cli::kMaxDomainId});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    Site site = mao::config::load_site(site_path);
    if (domain_option->count() > 0) site.domain = domain;
    print_site(site);
    if (generate->parsed()) return write_files(site, out, etc);
    return 0;
  } catch (const mao::config::ConfigError& e) {
    std::cerr << "mao-site: " << e.what() << '\n';
    return 2;
  }
}
