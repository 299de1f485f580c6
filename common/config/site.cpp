#include "config/site.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "config/toml_reader.hpp"

namespace mao::config {

using detail::TableReader;

const std::vector<InstanceKind>& instance_kinds() {
  // participants: every mao process makes one participant; the COSMOS
  // emulator speaks TCP only.
  static const std::vector<InstanceKind> kinds{
      {"controller", "mao-controller", 1, true, true, true, true},
      {"actuator", "mao-actuator", 1, true, true, true, true},
      {"sensor-bridge", "mao-sensor-bridge", 1, true, true, true, true},
      {"homology", "mao-homology", 1, true, true, true, true},
      {"scenario-player", "mao-scenario-player", 1, true, false, true, true},
      {"correlator-emulator", "mao-correlator-emulator", 1, true, false, true, false},
      {"cosmos-emulator", "mao-cosmos-emulator", 0, false, false, true, false},
      {"monitor", "mao-monitor", 1, false, false, true, false},
      {"record", "mao-record", 1, false, false, true, false},
      {"maoctl", "maoctl", 1, false, false, false, false},
  };
  return kinds;
}

namespace {

bool is_name(const std::string& s) {
  return !s.empty() && s.size() <= 32 &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-'; }) &&
         s.front() != '-';
}

// Dotted-quad IPv4, each part 0..255 without leading zeros.
bool is_ipv4(const std::string& s) {
  std::stringstream in(s);
  std::string part;
  int parts = 0;
  while (std::getline(in, part, '.')) {
    if (part.empty() || part.size() > 3 || !std::all_of(part.begin(), part.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return false;
    if (part.size() > 1 && part[0] == '0') return false;
    if (std::stoi(part) > 255) return false;
    ++parts;
  }
  return parts == 4 && s.back() != '.';
}

int first_octet(const std::string& ipv4) { return std::stoi(ipv4.substr(0, ipv4.find('.'))); }

// Linux interface names: 1..15 characters, no '/', ':' or white space.
bool is_interface_name(const std::string& s) {
  return !s.empty() && s.size() <= 15 && s != "." && s != ".." &&
         std::none_of(s.begin(), s.end(), [](char c) { return c == '/' || c == ':' || c <= ' ' || c == '"' || c == '\''; });
}

const InstanceKind* find_kind(const std::string& kind) {
  for (const auto& k : instance_kinds()) {
    if (kind == k.kind) return &k;
  }
  return nullptr;
}

std::string known_kinds(bool composable_only = false) {
  std::string out;
  for (const auto& k : instance_kinds()) {
    if (!composable_only || k.composable) out += (out.empty() ? "" : ", ") + std::string(k.kind);
  }
  return out;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

// ${address:HOST} -> that host's address; any other ${...} is an error.
std::string substitute(TableReader& reader, const std::string& key, const std::string& arg,
                       const std::map<std::string, std::string>& addresses) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = arg.find("${", at);
    if (open == std::string::npos) break;
    const std::size_t close = arg.find('}', open);
    const std::string ref = arg.substr(open + 2, close == std::string::npos ? std::string::npos : close - open - 2);
    if (close == std::string::npos || ref.rfind("address:", 0) != 0) {
      reader.fail(key, reader.raw().get(key), "argument \"" + arg + "\": only ${address:HOST} may be substituted");
    }
    const auto host = addresses.find(ref.substr(8));
    if (host == addresses.end()) {
      reader.fail(key, reader.raw().get(key), "argument \"" + arg + "\": unknown host \"" + ref.substr(8) + "\"");
    }
    out += arg.substr(at, open - at) + host->second;
    at = close + 1;
  }
  return out + arg.substr(at);
}

// A compose host's rules (site.hpp); `index` is its place in the file.
void check_composition(const Site& site, const SiteHost& host, std::size_t index) {
  const std::string key = "host[" + std::to_string(index) + "].compose";
  const auto members = site.composed_on(host);
  if (members.empty()) {
    throw ConfigError(site.source, key, "true",
                      "host \"" + host.name + "\" runs no service mao-services composes (" + known_kinds(true) + ")");
  }
  if (site.security) {
    throw ConfigError(site.source, key, "true",
                      "host \"" + host.name + "\": composing is refused with security = true (one process has one DDS "
                      "Security identity, and each service's status is bound to its own); run its services as separate "
                      "processes (compose = false)");
  }
  for (std::size_t a = 0; a < members.size(); ++a) {
    for (std::size_t b = a + 1; b < members.size(); ++b) {
      if (members[a]->kind == members[b]->kind) {
        throw ConfigError(site.source, key, "true",
                          "host \"" + host.name + "\" would compose two " + members[a]->kind + "s (\"" + members[a]->name +
                              "\" and \"" + members[b]->name + "\"): one process runs one of each; place one elsewhere");
      }
    }
  }
  const std::string name = composed_instance_name(host);
  for (const auto& i : site.instances) {
    if (i.name == name) {
      throw ConfigError(site.source, key, "true",
                        "the composed instance's name \"" + name + "\" is an instance's name already; rename that instance");
    }
  }
}

// What an instance's own unit gives its binary (MAO_ARGS).
std::vector<std::string> instance_arguments(const Site& site, const SiteInstance& instance) {
  std::vector<std::string> args;
  if (instance.info->participants > 0) args.insert(args.end(), {"--domain", std::to_string(site.domain), "--telescope", site.telescope});
  if (instance.info->takes_profile) args.insert(args.end(), {"--profile", instance.profile});
  if (instance.standby) args.emplace_back("--standby");
  if (instance.kind == "maoctl" || instance.kind == "monitor") {
    // What they expect to hear: a silent one is MISSING (service/expected.hpp).
    std::string expect;
    for (const auto& c : site.status_components()) expect += (expect.empty() ? "" : ",") + c;
    args.insert(args.end(), {"--expect", expect.empty() ? std::string("none") : expect});
  }
  args.insert(args.end(), instance.args.begin(), instance.args.end());
  return args;
}

std::string joined(const std::vector<std::string>& words, const char* separator = " ") {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : separator) + w;
  return out;
}

// The first lines of every environment file: where it came from, the host,
// the instance and the binary, and for a process with DDS (`identity` given)
// the DDS configuration, plus that identity's security fragment when the
// site is secured.
std::string environment_head(const Site& site, const std::string& host, const std::string& instance, const std::string& binary,
                             const std::string& unit_note, const std::string& etc_template,
                             const std::optional<std::string>& identity) {
  const std::string etc = replace_all(etc_template, "{host}", host);
  std::ostringstream e;
  e << "# Generated by mao-site from " << site.source << ": site " << site.name << ", host " << host << ", instance "
    << instance << ".\n"
    << "# systemd: EnvironmentFile of " << binary << "@" << instance << ".service" << unit_note << "\n"
    << "MAO_HOST=" << host << "\n"
    << "MAO_INSTANCE=" << instance << "\n"
    << "MAO_BINARY=" << binary << "\n";
  if (identity) {
    std::string uri = "file://" + etc + "/cyclonedds.xml";
    if (site.security) uri += ",file://" + etc + "/security/" + *identity + ".xml";
    e << "CYCLONEDDS_URI=\"" << uri << "\"\n";
  }
  return e.str();
}

}  // namespace

const SiteHost& Site::host(const std::string& host_name) const {
  for (const auto& h : hosts) {
    if (h.name == host_name) return h;
  }
  throw ConfigError(source, "host", host_name, "unknown host");
}

int Site::participants_on(const std::string& host) const {
  int n = 0;
  for (const auto& i : instances) n += i.host == host ? i.info->participants : 0;
  return n;
}

std::vector<const SiteInstance*> Site::composed_on(const SiteHost& on) const {
  std::vector<const SiteInstance*> members;
  if (!on.compose) return members;
  for (const auto& i : instances) {
    if (i.host == on.name && i.info->composable) members.push_back(&i);
  }
  return members;
}

std::string composed_instance_name(const SiteHost& host) { return host.name + "-services"; }

int Site::max_auto_participant_index() const {
  int busiest = 0;
  for (const auto& h : hosts) busiest = std::max(busiest, participants_on(h.name));
  return busiest + spare_participants;
}

Site parse_site(const std::string& text, const std::string& source) {
  const toml::table root = detail::parse_toml(text, source);
  TableReader top(root, source, "");
  Site site;
  site.source = source;
  site.name = top.string("site");
  if (!is_name(site.name)) top.fail("site", root.get("site"), "must be a name of a-z, 0-9 and '-'");
  site.telescope = top.string("telescope");
  if (site.telescope.empty() || site.telescope.size() > 31) {
    top.fail("telescope", root.get("telescope"), "must be 1 to 31 characters (the DDS key)");
  }
  const auto domain = top.unsigned_integer("domain", 0);
  if (domain > 230) top.fail("domain", root.get("domain"), "must be a DDS domain id 0..230");
  site.domain = static_cast<int>(domain);
  site.profile = top.string("profile");
  site.multicast = top.boolean("allow_multicast", false);
  site.security = top.boolean("security", false);
  const auto spare = top.unsigned_integer("spare_participants", 4);
  if (spare > 100) top.fail("spare_participants", root.get("spare_participants"), "must be at most 100");
  site.spare_participants = static_cast<int>(spare);
  top.optional_string("description");

  std::map<std::string, std::string> addresses;  // host -> address
  std::map<std::string, std::string> address_owner;
  auto hosts = top.array_of_tables("host", true);
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    auto& h = hosts[i];
    SiteHost host{h.string("name"), h.string("interface"), h.string("address")};
    host.compose = h.boolean("compose", false);
    h.optional_string("description");
    auto at = [&](const char* key) { return h.raw().get(key); };
    if (!is_name(host.name)) h.fail("name", at("name"), "must be a name of a-z, 0-9 and '-' (at most 32)");
    if (addresses.count(host.name) != 0) h.fail("name", at("name"), "host \"" + host.name + "\" is defined twice");
    if (!is_interface_name(host.interface)) {
      h.fail("interface", at("interface"), "must be a network interface name (1..15 characters, no '/', ':' or blanks)");
    }
    if (!is_ipv4(host.address)) h.fail("address", at("address"), "must be an IPv4 address a.b.c.d");
    const int first = first_octet(host.address);
    if (first == 0 || first >= 224) {
      h.fail("address", at("address"), "must be a unicast address (not 0.x, multicast or reserved)");
    }
    if (const auto owner = address_owner.find(host.address); owner != address_owner.end()) {
      h.fail("address", at("address"), "duplicate address: host \"" + owner->second + "\" has it too");
    }
    h.finish();
    addresses[host.name] = host.address;
    address_owner[host.address] = host.name;
    site.hosts.push_back(host);
  }

  std::set<std::string> instance_names;
  auto instances = top.array_of_tables("instance", true);
  for (auto& s : instances) {
    auto at = [&](const char* key) { return s.raw().get(key); };
    SiteInstance inst;
    inst.kind = s.string("kind");
    inst.info = find_kind(inst.kind);
    if (inst.info == nullptr) s.fail("kind", at("kind"), "unknown kind (known: " + known_kinds() + ")");
    inst.name = s.optional_string("name").value_or(inst.kind);
    if (!is_name(inst.name)) s.fail("name", at("name"), "must be a name of a-z, 0-9 and '-' (at most 32)");
    if (!instance_names.insert(inst.name).second) {
      s.fail(at("name") ? "name" : "kind", at("name") ? at("name") : at("kind"),
             "instance name \"" + inst.name + "\" is used twice (give each a distinct name)");
    }
    inst.identity = s.optional_string("identity").value_or(inst.name);
    if (!is_name(inst.identity)) s.fail("identity", at("identity"), "must be a name of a-z, 0-9 and '-' (at most 32)");
    inst.host = s.string("host");
    if (addresses.count(inst.host) == 0) {
      std::string known;
      for (const auto& h : site.hosts) known += (known.empty() ? "" : ", ") + h.name;
      s.fail("host", at("host"), "unknown host (hosts: " + known + ")");
    }
    inst.profile = s.optional_string("profile").value_or(site.profile);
    if (s.has("profile") && !inst.info->takes_profile) s.fail("profile", at("profile"), inst.kind + " takes no profile");
    inst.standby = s.boolean("standby", false);
    if (inst.standby && !inst.info->loop_role) {
      s.fail("standby", at("standby"), "only a loop role (controller, actuator, sensor-bridge, homology) has a hot standby");
    }
    for (const auto& raw : s.strings("args")) {
      if (raw.empty() || std::any_of(raw.begin(), raw.end(), [](char c) { return c <= ' ' || c == '"' || c == '\'' || c == '\\'; })) {
        s.fail("args", at("args"), "argument \"" + raw + "\": no blanks, quotes or backslashes (the environment file splits on blanks)");
      }
      for (const char* owned : {"--domain", "--telescope", "--profile", "--dds-config", "--standby", "--expect"}) {
        if (raw == owned || raw.rfind(std::string(owned) + "=", 0) == 0) {
          s.fail("args", at("args"), "argument \"" + raw + "\" is set by the site (use the site's keys)");
        }
      }
      inst.args.push_back(substitute(s, "args", raw, addresses));
    }
    s.finish();
    site.instances.push_back(inst);
  }
  top.finish();

  for (const auto& h : site.hosts) {
    if (std::none_of(site.instances.begin(), site.instances.end(), [&](const SiteInstance& i) { return i.host == h.name; })) {
      throw ConfigError(source, "host", h.name, "host runs no instance (remove it or place one on it)");
    }
  }
  for (const auto& k : instance_kinds()) {
    if (!k.loop_role) continue;
    std::vector<const SiteInstance*> live;
    for (const auto& i : site.instances) {
      if (i.kind == k.kind && !i.standby) live.push_back(&i);
    }
    if (live.empty()) {
      throw ConfigError(source, "instance", k.kind,
                        "the loop needs a " + std::string(k.kind) + " on some host; none is placed (a standby alone does not count)");
    }
    if (live.size() > 1) {
      throw ConfigError(source, "instance", k.kind,
                        "two " + std::string(k.kind) + "s (\"" + live[0]->name + "\" on " + live[0]->host + ", \"" +
                            live[1]->name + "\" on " + live[1]->host +
                            "): one live instance per role; mark the other standby = true");
    }
  }
  for (std::size_t h = 0; h < site.hosts.size(); ++h) {
    if (site.hosts[h].compose) check_composition(site, site.hosts[h], h);
  }
  return site;
}

std::vector<std::string> Site::status_components() const {
  std::vector<std::string> kinds;
  for (const auto& instance : instances) {
    if (instance.info->composable && std::find(kinds.begin(), kinds.end(), instance.kind) == kinds.end()) {
      kinds.push_back(instance.kind);
    }
  }
  std::sort(kinds.begin(), kinds.end());
  return kinds;
}

Site load_site(const std::string& path) { return parse_site(detail::read_regular_file(path, "site"), path); }

std::string cyclone_config_xml(const Site& site, const SiteHost& host) {
  std::ostringstream x;
  const char* mc = site.multicast ? "true" : "false";
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Generated by mao-site from " << xml_escape(site.source) << ": site " << site.name << ", host " << host.name
    << ".\n     DDS on " << xml_escape(host.interface) << " (" << host.address << ") only; unicast discovery of every host"
    << (site.multicast ? "; multicast allowed by the site" : "; no multicast") << ".\n"
    << "     MaxAutoParticipantIndex " << site.max_auto_participant_index() << ": the busiest host's "
    << site.max_auto_participant_index() - site.spare_participants << " participants + " << site.spare_participants
    << " spare (this host: " << site.participants_on(host.name) << "). -->\n"
    << "<CycloneDDS xmlns=\"https://cdds.io/config\">\n"
    << "  <Domain Id=\"any\">\n"
    << "    <General>\n"
    << "      <Interfaces><NetworkInterface name=\"" << xml_escape(host.interface) << "\" multicast=\"" << mc
    << "\"/></Interfaces>\n"
    << "      <AllowMulticast>" << mc << "</AllowMulticast>\n"
    << "      <EnableMulticastLoopback>" << mc << "</EnableMulticastLoopback>\n"
    << "    </General>\n"
    << "    <Sizing>\n      <ReceiveBufferSize>256KiB</ReceiveBufferSize>\n    </Sizing>\n"
    << "    <Discovery>\n"
    << "      <ParticipantIndex>auto</ParticipantIndex>\n"
    << "      <MaxAutoParticipantIndex>" << site.max_auto_participant_index() << "</MaxAutoParticipantIndex>\n"
    << "      <Peers>\n";
  for (const auto& h : site.hosts) x << "        <Peer Address=\"" << h.address << "\"/>  <!-- " << h.name << " -->\n";
  x << "      </Peers>\n"
    << "      <LeaseDuration>2s</LeaseDuration>\n"
    << "    </Discovery>\n"
    << "  </Domain>\n"
    << "</CycloneDDS>\n";
  return x.str();
}

std::string instance_environment(const Site& site, const SiteInstance& instance, const std::string& etc_template) {
  const bool dds = instance.info->participants > 0;
  return environment_head(site, instance.host, instance.name, instance.info->binary,
                          instance.info->daemon ? "" : " (a tool: source it in a shell, then run $MAO_BINARY $MAO_ARGS ...)",
                          etc_template, dds ? std::optional<std::string>(instance.identity) : std::nullopt) +
         "MAO_ARGS=\"" + joined(instance_arguments(site, instance)) + "\"\n";
}

std::string composed_environment(const Site& site, const SiteHost& host, const std::string& etc_template) {
  const auto members = site.composed_on(host);
  std::vector<std::string> kinds, names, sections;
  for (const auto* m : members) {
    kinds.push_back(m->kind);
    names.push_back(m->name);
    sections.insert(sections.end(), {"--for", m->kind});
    const auto own = instance_arguments(site, *m);
    sections.insert(sections.end(), own.begin(), own.end());
  }
  // Security is refused on a compose host (check_composition), so the
  // identity names no fragment; the site's configuration is the process's.
  return environment_head(site, host.name, composed_instance_name(host), "mao-services",
                          " (compose = true: " + joined(names, ", ") + " in one process)", etc_template,
                          composed_instance_name(host)) +
         "MAO_ARGS=\"--run " + joined(kinds, ",") + " " + joined(sections) + "\"\n";
}

std::vector<GeneratedFile> generate_site(const Site& site, const std::string& etc) {
  std::vector<GeneratedFile> files;
  std::ostringstream tsv;
  tsv << "# host\tinterface\taddress\tparticipants (mao-site, " << site.source << ")\n";
  for (const auto& h : site.hosts) {
    tsv << h.name << '\t' << h.interface << '\t' << h.address << '\t' << site.participants_on(h.name) << '\n';
    files.push_back({h.name + "/cyclonedds.xml", cyclone_config_xml(site, h)});
    std::ostringstream units;
    const auto composed = site.composed_on(h);
    if (!composed.empty()) {
      files.push_back({h.name + "/instances/" + composed_instance_name(h) + ".env", composed_environment(site, h, etc)});
      units << "mao-services@" << composed_instance_name(h) << ".service\n";
    }
    for (const auto& i : site.instances) {
      if (i.host != h.name || std::find(composed.begin(), composed.end(), &i) != composed.end()) continue;
      files.push_back({h.name + "/instances/" + i.name + ".env", instance_environment(site, i, etc)});
      if (i.info->daemon) units << i.info->binary << '@' << i.name << ".service\n";
    }
    files.push_back({h.name + "/units.txt", units.str()});
  }
  files.push_back({"hosts.tsv", tsv.str()});
  return files;
}

}  // namespace mao::config
