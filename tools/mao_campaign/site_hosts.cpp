#include "site_hosts.hpp"

#include "supervisor.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mao::campaign {

namespace fs = std::filesystem;

namespace {

// The program's path from PATH (execv takes a path); empty when not found.
std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr && *path != '\0' ? path : "/usr/sbin:/usr/bin:/sbin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path p = fs::path(d) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  for (const char* d : {"/usr/sbin", "/sbin"}) {  // root's PATH may lack them
    const fs::path p = fs::path(d) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return {};
}

}  // namespace

SiteHosts::SiteHosts(const fs::path& site_file, const fs::path& out_dir, const fs::path& bin_dir,
                     const fs::path& netns_script, std::string prefix)
    : dir_(out_dir / "site"), tsv_(out_dir / "site" / "hosts.tsv"), netns_script_(netns_script),
      log_dir_(out_dir / "logs"), prefix_(std::move(prefix)) {
  fs::create_directories(log_dir_);
  ip_ = find_program("ip");
  env_ = find_program("env");
  if (::geteuid() != 0 || ip_.empty()) {
    skip_reason_ = "network faults need network namespaces: root and ip(8) (iproute2)";
    return;
  }
  if (!fs::is_regular_file(netns_script_)) {
    skip_reason_ = "network faults need deploy/hosts-netns.sh (a source tree's; not found at " + netns_script_.string() + ")";
    return;
  }
  fs::remove_all(dir_);
  const auto gen = run_to_end({(bin_dir / "mao-site").string(), "generate", site_file.string(), "--out", dir_.string(),
                                "--etc", (dir_ / "{host}").string()},
                               log_dir_ / "mao-site.log", std::chrono::seconds(30));
  if (gen.exit_code != 0) throw std::runtime_error("mao-site generate " + site_file.string() + " failed: " + gen.output);
  // hosts.tsv: name, interface, address, participants; each host's
  // instances are its folder's instances/<name>.env.
  std::ifstream tsv(tsv_);
  for (std::string line; std::getline(tsv, line);) {
    if (line.empty() || line[0] == '#') continue;
    const std::string host = line.substr(0, line.find('\t'));
    configs_[host] = dir_ / host / "cyclonedds.xml";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_ / host / "instances", ec)) {
      if (e.path().extension() == ".env") instance_host_[e.path().stem().string()] = host;
    }
  }
  if (configs_.empty()) throw std::runtime_error("mao-site wrote no host into " + tsv_.string());
  ::setenv("MAO_HOSTS_TSV", tsv_.c_str(), 1);  // hosts-netns.sh partition / limit read it
  const auto up = run_to_end({"/bin/bash", netns_script_.string(), "up", prefix_, tsv_.string()},
                              log_dir_ / "netns.log", std::chrono::seconds(60));
  if (up.exit_code == 77) {
    skip_reason_ = "network faults need network namespaces: " + up.output;
    return;
  }
  up_ = true;  // `down` removes whatever part of `up` was made
  if (up.exit_code != 0) throw std::runtime_error("hosts-netns.sh up " + prefix_ + " failed: " + up.output);
}

SiteHosts::~SiteHosts() {
  if (!up_) return;
  try {
    run_to_end({"/bin/bash", netns_script_.string(), "down", prefix_, tsv_.string()}, log_dir_ / "netns.log",
                std::chrono::seconds(60));
  } catch (...) {
    // The next `up` with this prefix removes leftovers first.
  }
}

const std::string& SiteHosts::host_of(const std::string& instance) const {
  const auto it = instance_host_.find(instance);
  if (it == instance_host_.end()) {
    throw std::runtime_error("the site places no instance '" + instance + "' on a host (" + tsv_.string() + ")");
  }
  return it->second;
}

std::vector<std::string> SiteHosts::wrap(const std::string& instance, const std::vector<std::string>& argv) const {
  const std::string& host = host_of(instance);
  std::vector<std::string> out{ip_, "netns", "exec", prefix_ + "-" + host, env_,
                               "CYCLONEDDS_URI=file://" + configs_.at(host).string()};
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

void SiteHosts::net(const std::string& command, const std::string& host, const std::string& arg) const {
  std::vector<std::string> argv{"/bin/bash", netns_script_.string(), command, prefix_, host};
  if (!arg.empty()) argv.push_back(arg);
  const auto r = run_to_end(argv, log_dir_ / "netns.log", std::chrono::seconds(30));
  if (r.exit_code != 0) {
    throw std::runtime_error("hosts-netns.sh " + command + " " + prefix_ + " " + host + " failed: " + r.output);
  }
}

SiteHosts::Visit::Visit(const SiteHosts& hosts, const std::string& host) {
  home_ = ::open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
  const std::string path = "/var/run/netns/" + hosts.prefix_ + "-" + host;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (home_ < 0 || fd < 0 || ::setns(fd, CLONE_NEWNET) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    if (home_ >= 0) ::close(home_);
    throw std::runtime_error("cannot enter the network namespace " + path + ": " + why);
  }
  ::close(fd);
  if (const char* uri = std::getenv("CYCLONEDDS_URI")) uri_ = uri;
  ::setenv("CYCLONEDDS_URI", ("file://" + hosts.config_of(host).string()).c_str(), 1);
}

SiteHosts::Visit::~Visit() {
  if (home_ < 0) return;
  ::setns(home_, CLONE_NEWNET);
  ::close(home_);
  if (uri_.empty()) {
    ::unsetenv("CYCLONEDDS_URI");
  } else {
    ::setenv("CYCLONEDDS_URI", uri_.c_str(), 1);
  }
}

}  // namespace mao::campaign
