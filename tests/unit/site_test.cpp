// The site description (common/config/site) and mao-site: the generated
// Cyclone configuration and environment files, checked line by line against
// the site written here, and every kind of mistake refused by name.

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <string>

#include "config/site.hpp"
#include "tool_run.hpp"

namespace mao::config {
namespace {

// Two hosts, the four loop roles, a tool; `extra` is appended.
std::string site_text(const std::string& extra = "", const std::string& top = "") {
  return "site = \"t\"\ntelescope = \"nobeyama45m\"\ndomain = 7\nprofile = \"nobeyama45m-paper\"\n" + top +
         "[[host]]\nname = \"a\"\ninterface = \"eth0\"\naddress = \"10.1.0.1\"\n"
         "[[host]]\nname = \"b\"\ninterface = \"ens3\"\naddress = \"10.1.0.2\"\n"
         "[[instance]]\nkind = \"controller\"\nhost = \"a\"\nargs = [\"--enable\"]\n"
         "[[instance]]\nkind = \"homology\"\nhost = \"a\"\n"
         "[[instance]]\nkind = \"sensor-bridge\"\nhost = \"a\"\n"
         "[[instance]]\nkind = \"actuator\"\nhost = \"b\"\nargs = [\"--cosmos-host\", \"${address:a}\"]\n"
         "[[instance]]\nkind = \"cosmos-emulator\"\nhost = \"b\"\n" +
         extra;
}

std::string error_of(const std::string& text) {
  try {
    parse_site(text, "s.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

const GeneratedFile& file(const std::vector<GeneratedFile>& files, const std::string& path) {
  const auto it = std::find_if(files.begin(), files.end(), [&](const GeneratedFile& f) { return f.path == path; });
  if (it == files.end()) throw std::runtime_error("not generated: " + path);
  return *it;
}

TEST(Site, EachHostGetsItsInterfaceOnlyEveryHostAsPeerAndNoMulticast) {
  const auto sut = parse_site(site_text(), "s.toml");
  // Participants: a runs 3, b runs 1 (the COSMOS emulator has none); 3 + 4 spare.
  EXPECT_EQ(sut.participants_on("a"), 3);
  EXPECT_EQ(sut.participants_on("b"), 1);
  EXPECT_EQ(sut.max_auto_participant_index(), 7);
  const auto files = generate_site(sut);
  const std::string xml = file(files, "b/cyclonedds.xml").text;
  EXPECT_NE(xml.find("<NetworkInterface name=\"ens3\" multicast=\"false\"/>"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("eth0\""), std::string::npos) << "only b's own interface";
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer Address=\"10.1.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer Address=\"10.1.0.2\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>7</MaxAutoParticipantIndex>"), std::string::npos);
  EXPECT_NE(xml.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos);
  const auto with_multicast = generate_site(parse_site(site_text("", "allow_multicast = true\n"), "s.toml"));
  EXPECT_NE(file(with_multicast, "a/cyclonedds.xml").text.find("<AllowMulticast>true</AllowMulticast>"), std::string::npos);
  EXPECT_EQ(file(files, "hosts.tsv").text.substr(file(files, "hosts.tsv").text.find('\n') + 1),
            "a\teth0\t10.1.0.1\t3\nb\tens3\t10.1.0.2\t1\n");
  EXPECT_EQ(file(files, "a/units.txt").text,
            "mao-controller@controller.service\nmao-homology@homology.service\nmao-sensor-bridge@sensor-bridge.service\n");
}

// Issue 24 item 4: maoctl and mao-monitor must know which components should
// be there. A site's are its service instances by kind (a hot standby is the
// same component); mao-site hands them to the site's maoctl and monitor.
TEST(Site, MaoctlAndTheMonitorAreToldTheSitesComponentsAsExpect) {
  const auto sut = parse_site(site_text("[[instance]]\nname = \"controller-2\"\nkind = \"controller\"\nhost = \"b\"\nstandby = true\n"
                                        "[[instance]]\nkind = \"monitor\"\nhost = \"b\"\n"
                                        "[[instance]]\nkind = \"maoctl\"\nhost = \"b\"\n"),
                              "s.toml");
  // No scenario player here; the COSMOS emulator and the tools send no status.
  EXPECT_EQ(sut.status_components(), (std::vector<std::string>{"actuator", "controller", "homology", "sensor-bridge"}));
  const auto files = generate_site(sut);
  for (const char* tool : {"b/instances/monitor.env", "b/instances/maoctl.env"}) {
    EXPECT_NE(file(files, tool).text.find(" --expect actuator,controller,homology,sensor-bridge"), std::string::npos)
        << file(files, tool).text;
  }
  EXPECT_EQ(file(files, "b/instances/actuator.env").text.find("--expect"), std::string::npos);
  // The site sets it: an instance's own --expect is refused.
  EXPECT_NE(error_of(site_text("[[instance]]\nkind = \"maoctl\"\nhost = \"b\"\nargs = [\"--expect\", \"none\"]\n"))
                .find("argument \"--expect\" is set by the site"),
            std::string::npos);
}

TEST(Site, EnvironmentFilesCarryTheConfigurationTheSitesOptionsAndTheSecurityFragment) {
  const auto files = generate_site(parse_site(site_text(), "s.toml"), "/srv/{host}");
  const std::string env = file(files, "b/instances/actuator.env").text;
  EXPECT_NE(env.find("\nMAO_BINARY=mao-actuator\n"), std::string::npos) << env;
  EXPECT_NE(env.find("\nCYCLONEDDS_URI=\"file:///srv/b/cyclonedds.xml\"\n"), std::string::npos) << env;
  EXPECT_NE(env.find("\nMAO_ARGS=\"--domain 7 --telescope nobeyama45m --profile nobeyama45m-paper --cosmos-host 10.1.0.1\"\n"),
            std::string::npos)
      << env;
  const std::string emulator = file(files, "b/instances/cosmos-emulator.env").text;
  EXPECT_EQ(emulator.find("CYCLONEDDS_URI"), std::string::npos) << "no DDS, no DDS configuration";
  EXPECT_NE(emulator.find("\nMAO_ARGS=\"\"\n"), std::string::npos) << emulator;
  const auto secured = generate_site(parse_site(site_text("", "security = true\n"), "s.toml"));
  EXPECT_NE(file(secured, "a/instances/controller.env")
                .text.find("CYCLONEDDS_URI=\"file:///etc/mao/cyclonedds.xml,file:///etc/mao/security/controller.xml\""),
            std::string::npos);
  const auto recorder = generate_site(parse_site(
      site_text("[[instance]]\nkind = \"record\"\nhost = \"b\"\nidentity = \"recorder\"\n", "security = true\n"), "s.toml"));
  EXPECT_NE(file(recorder, "b/instances/record.env").text.find(",file:///etc/mao/security/recorder.xml\""), std::string::npos)
      << "the fragment of the instance's identity";
  const auto standby = generate_site(parse_site(
      site_text("[[instance]]\nname = \"controller-2\"\nkind = \"controller\"\nhost = \"b\"\nstandby = true\n"), "s.toml"));
  EXPECT_NE(file(standby, "b/instances/controller-2.env").text.find("--profile nobeyama45m-paper --standby\""),
            std::string::npos);
}

TEST(Site, EveryMistakeIsRefusedNamingIt) {
  const std::string two_hosts_same_address =
      "[[host]]\nname = \"c\"\ninterface = \"eth0\"\naddress = \"10.1.0.2\"\n[[instance]]\nkind = \"maoctl\"\nhost = \"c\"\n";
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases{
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"z\"\n"), "instance[5].host = \"z\": unknown host (hosts: a, b)"},
      {site_text(two_hosts_same_address), "host[2].address = \"10.1.0.2\": duplicate address: host \"b\" has it too"},
      {site_text("[[instance]]\nname = \"c2\"\nkind = \"controller\"\nhost = \"b\"\n"),
       "instance = controller: two controllers (\"controller\" on a, \"c2\" on b): one live instance per role"},
      {site_text("[[instance]]\nkind = \"homology\"\nhost = \"b\"\n"), "instance name \"homology\" is used twice"},
      {site_text("[[instance]]\nkind = \"monitor\"\n"), "instance[5].host: missing required key"},
      {site_text("[[instance]]\nkind = \"spy\"\nhost = \"a\"\n"), "instance[5].kind = \"spy\": unknown kind (known: controller,"},
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"a\"\nargs = [\"--domain\", \"3\"]\n"),
       "argument \"--domain\" is set by the site"},
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"a\"\nargs = [\"--out\", \"my dir\"]\n"), "no blanks, quotes"},
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"a\"\nargs = [\"${address:q}\"]\n"), "unknown host \"q\""},
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"a\"\nstandby = true\n"), "only a loop role"},
      {site_text("[[instance]]\nkind = \"monitor\"\nhost = \"a\"\ncolour = 1\n"), "instance[5].colour = 1: unknown key"},
      {site_text("", "allow_multicast = \"no\"\n"), "allow_multicast = \"no\""},
      {site_text("[[host]]\nname = \"idle\"\ninterface = \"eth0\"\naddress = \"10.1.0.9\"\n"),
       "host = idle: host runs no instance"},
      {site_text("[[host]]\nname = \"c\"\ninterface = \"eth0\"\naddress = \"10.1.0.300\"\n"), "must be an IPv4 address"},
      {site_text("[[host]]\nname = \"c\"\ninterface = \"eth0\"\naddress = \"239.0.0.1\"\n"), "must be a unicast address"},
      {site_text("[[host]]\nname = \"a\"\ninterface = \"eth0\"\naddress = \"10.1.0.9\"\n"), "host \"a\" is defined twice"},
      {std::regex_replace(site_text(), std::regex("domain = 7"), "domain = 231"), "domain = 231: must be a DDS domain id 0..230"},
  };
  for (const auto& c : cases) {
    EXPECT_NE(error_of(c.text).find(c.expected), std::string::npos) << "expected: " << c.expected << "\ngot: " << error_of(c.text);
  }
  // A loop role on no host.
  std::string no_actuator = site_text();
  no_actuator.erase(no_actuator.find("[[instance]]\nkind = \"actuator\""),
                    std::string("[[instance]]\nkind = \"actuator\"\nhost = \"b\"\nargs = [\"--cosmos-host\", \"${address:a}\"]\n").size());
  EXPECT_NE(error_of(no_actuator).find("instance = actuator: the loop needs a actuator on some host"), std::string::npos)
      << error_of(no_actuator);
}

// `site_text()` with `compose = true` on host `host`.
std::string composing(const std::string& host, const std::string& extra = "", const std::string& top = "") {
  const std::string name = "name = \"" + host + "\"\n";
  std::string text = site_text(extra, top);
  text.insert(text.find(name) + name.size(), "compose = true\n");
  return text;
}

TEST(Site, AComposeHostRunsItsServicesInOneMaoServicesUnitEachWithItsOwnUnitsArguments) {
  const auto separate = generate_site(parse_site(site_text(), "s.toml"));
  const auto site = parse_site(composing("a"), "s.toml");
  EXPECT_TRUE(site.hosts[0].compose);
  EXPECT_FALSE(site.hosts[1].compose);
  EXPECT_EQ(site.participants_on("a"), 3) << "one participant per service, composed or not";
  const auto files = generate_site(site);
  EXPECT_EQ(file(files, "a/units.txt").text, "mao-services@a-services.service\n");
  for (const char* gone : {"a/instances/controller.env", "a/instances/homology.env", "a/instances/sensor-bridge.env"}) {
    EXPECT_THROW(file(files, gone), std::runtime_error) << gone << ": composed, so no unit of its own";
  }
  const std::string env = file(files, "a/instances/a-services.env").text;
  EXPECT_NE(env.find("\nMAO_INSTANCE=a-services\nMAO_BINARY=mao-services\n"), std::string::npos) << env;
  EXPECT_NE(env.find("\nCYCLONEDDS_URI=\"file:///etc/mao/cyclonedds.xml\"\n"), std::string::npos) << env;
  // Written out by hand: the three in the file's order, each with what its
  // own unit would have had.
  const std::string common = "--domain 7 --telescope nobeyama45m --profile nobeyama45m-paper";
  EXPECT_NE(env.find("\nMAO_ARGS=\"--run controller,homology,sensor-bridge --for controller " + common +
                     " --enable --for homology " + common + " --for sensor-bridge " + common + "\"\n"),
            std::string::npos)
      << env;
  // And against the separate units' files, section by section.
  const std::string composed_args = env.substr(env.find("MAO_ARGS=\"") + 10);
  for (const char* kind : {"controller", "homology", "sensor-bridge"}) {
    const std::string own = file(separate, "a/instances/" + std::string(kind) + ".env").text;
    const std::string own_args = own.substr(own.find("MAO_ARGS=\"") + 10, own.rfind('"') - own.find("MAO_ARGS=\"") - 10);
    EXPECT_NE(composed_args.find("--for " + std::string(kind) + " " + own_args), std::string::npos) << kind;
  }
  // Host b composes its actuator; the COSMOS emulator is not a service
  // mao-services runs, so it keeps its own unit.
  const auto both = generate_site(parse_site(composing("b", "", ""), "s.toml"));
  EXPECT_EQ(file(both, "b/units.txt").text, "mao-services@b-services.service\nmao-cosmos-emulator@cosmos-emulator.service\n");
  EXPECT_NE(file(both, "b/instances/b-services.env").text.find("MAO_ARGS=\"--run actuator --for actuator --domain 7"),
            std::string::npos);
  EXPECT_NO_THROW(file(both, "b/instances/cosmos-emulator.env"));
}

TEST(Site, ACompositionThatCannotWorkIsRefusedNamingIt) {
  struct Case {
    std::string text, expected;
  };
  const std::string tools_host =
      "[[host]]\nname = \"c\"\ninterface = \"eth0\"\naddress = \"10.1.0.3\"\ncompose = true\n"
      "[[instance]]\nkind = \"monitor\"\nhost = \"c\"\n";
  const std::vector<Case> cases{
      {site_text(tools_host),
       "host[2].compose = true: host \"c\" runs no service mao-services composes (controller, actuator, sensor-bridge, "
       "homology, scenario-player)"},
      {composing("a", "", "security = true\n"), "host[0].compose = true: host \"a\": composing is refused with security = true"},
      {composing("a", "[[instance]]\nname = \"c2\"\nkind = \"controller\"\nhost = \"a\"\nstandby = true\n"),
       "host \"a\" would compose two controllers (\"controller\" and \"c2\")"},
      {composing("a", "[[instance]]\nname = \"a-services\"\nkind = \"monitor\"\nhost = \"b\"\n"),
       "the composed instance's name \"a-services\" is an instance's name already"},
      {std::regex_replace(composing("a"), std::regex("compose = true"), "compose = \"yes\""), "compose = \"yes\""},
  };
  for (const auto& c : cases) {
    EXPECT_NE(error_of(c.text).find(c.expected), std::string::npos) << "expected: " << c.expected << "\ngot: " << error_of(c.text);
  }
}

TEST(MaoSite, TheShippedSitesGenerateAndABadOneExits2) {
  const auto dir = testing::fresh_dir("mao-site", "shipped");
  for (const char* site : {"nobeyama45m", "netns-test", "netns-instruments"}) {
    const auto r = testing::run_tool_logged("mao-site",
                                            "generate " + std::string(MAO_SOURCE_DIR) + "/deploy/sites/" + site + ".toml --out " +
                                                (dir / site).string(),
                                            dir / (std::string(site) + ".log"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(std::filesystem::exists(dir / site / "control" / "instances" / "controller.env")) << r.output;
  }
  EXPECT_NE(testing::slurp(dir / "nobeyama45m" / "drive" / "cyclonedds.xml").find("name=\"eth1\" multicast=\"false\""),
            std::string::npos);
  std::ofstream(dir / "bad.toml") << site_text("[[instance]]\nkind = \"monitor\"\nhost = \"z\"\n");
  const auto bad = testing::run_tool_logged("mao-site", "check " + (dir / "bad.toml").string(), dir / "bad.log");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("bad.toml:"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("unknown host"), std::string::npos) << bad.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mao::config
