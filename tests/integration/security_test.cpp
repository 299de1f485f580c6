// DDS Security (issue 11; README, "DDS Security"): the keystore tool and its
// policy, then the services as processes, each under its own identity from a
// keystore generated here into a temporary directory (no key is committed),
// against forged participants (tests/integration/forger.cpp): none, another
// CA's, an expired one, and valid identities without the grant. Domains
// 130-139.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <nlohmann/json.hpp>
#include <string>

#include "../unit/tool_run.hpp"
#include "loop_helpers.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

const std::string kSource = MAO_SOURCE_DIR;
const std::string kKeystoreTool = kSource + "/deploy/mao-keystore";
const std::string kPolicy = kSource + "/deploy/security/policy.toml";

// CYCLONEDDS_URI for a process under `identity` of `keystore`: the loopback
// network configuration, then the identity's Security fragment (Cyclone
// merges the two).
std::string secured_uri(const fs::path& keystore, const std::string& identity) {
  return loopback_config_uri() + ",file://" + (keystore / (identity + ".xml")).string();
}

// `mao-keystore ARGS`, its output in dir/<log>; the exit code and output.
Outcome keystore(const std::string& args, const fs::path& dir, const std::string& log = "keystore.log") {
  return run_command_logged(kKeystoreTool, args, dir / log, 120);
}

// A keystore for domains 130-139 in dir/name with the repository's policy
// (only the listed identities when `only` is given: quicker).
fs::path make_keystore(const fs::path& dir, const std::string& name, const std::string& only = "",
                       const std::string& domains = "130-139") {
  const fs::path ks = dir / name;
  const auto r = keystore("create '" + ks.string() + "' --domains " + domains + (only.empty() ? "" : " --only " + only),
                          dir, name + "-create.log");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return ks;
}

// A built tool run under CYCLONEDDS_URI = uri, output in dir/log.
Outcome run_as(const std::string& uri, const std::string& tool, const std::string& args, const fs::path& log,
               int bound_s = 30) {
  return run_command_logged("env CYCLONEDDS_URI='" + uri + "' " + std::string(MAO_BINARY_DIR) + "/bin/" + tool,
                            args, log, bound_s);
}

// A service started with CYCLONEDDS_URI = uri (this process's own value is
// restored: its participant, if any, was configured when it was created).
std::unique_ptr<ServiceProcess> start_as(const std::string& uri, const std::string& binary,
                                         const std::vector<std::string>& args, const fs::path& log) {
  const std::string saved = std::getenv("CYCLONEDDS_URI") ? std::getenv("CYCLONEDDS_URI") : "";
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  auto p = std::make_unique<ServiceProcess>(binary, args, log);
  ::setenv("CYCLONEDDS_URI", saved.c_str(), 1);
  return p;
}

std::vector<std::string> service_args(int domain, const std::string& profile) {
  return {"--domain", std::to_string(domain), "--profile", profile, "--sample-interval", "0.01",
          "--enable",  "--heartbeat", "0.2"};
}

std::set<std::string> topics_in(const std::string& text) {
  std::set<std::string> out;
  const std::regex topic("<topic>([a-z_]+)</topic>");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), topic); it != std::sregex_iterator(); ++it) {
    out.insert((*it)[1]);
  }
  return out;
}

// The <publish> or <subscribe> blocks of a permissions document, each as
// its topics and partition patterns.
struct Grant {
  std::set<std::string> topics;
  std::set<std::string> partitions;
};
std::vector<Grant> grants(const fs::path& permissions_xml, const std::string& kind) {
  const std::string text = slurp(permissions_xml);
  std::vector<Grant> out;
  const std::regex partition("<partition>([^<]*)</partition>");
  for (std::size_t a = text.find("<" + kind + ">"); a != std::string::npos; a = text.find("<" + kind + ">", a + 1)) {
    const auto b = text.find("</" + kind + ">", a);
    if (b == std::string::npos) break;
    const std::string block = text.substr(a, b - a);
    Grant g;
    g.topics = topics_in(block);
    for (auto it = std::sregex_iterator(block.begin(), block.end(), partition); it != std::sregex_iterator(); ++it) {
      g.partitions.insert((*it)[1]);
    }
    out.push_back(g);
  }
  return out;
}

// Every topic of the <publish> or <subscribe> blocks of a permissions document.
std::set<std::string> granted(const fs::path& permissions_xml, const std::string& kind) {
  std::set<std::string> out;
  for (const auto& g : grants(permissions_xml, kind)) out.insert(g.topics.begin(), g.topics.end());
  return out;
}

TEST(Keystore, ThePolicyNamesExactlyTheTopicsOfTheCode) {
  // Every kTopic* of common/dds_layer/topics.hpp is in the policy's topic
  // list and the other way round: a topic added to the code without a grant
  // would be refused to every service under DDS Security.
  const std::string code = slurp(kSource + "/common/dds_layer/topics.hpp");
  std::set<std::string> from_code;
  const std::regex constant("kTopic[A-Za-z]+ = \"([a-z_]+)\"");
  for (auto it = std::sregex_iterator(code.begin(), code.end(), constant); it != std::sregex_iterator(); ++it) {
    from_code.insert((*it)[1]);
  }
  const std::string policy = slurp(kPolicy);
  const auto a = policy.find("\ntopics = ["), b = policy.find(']', a);
  ASSERT_NE(a, std::string::npos);
  std::set<std::string> from_policy;
  const std::regex quoted("\"([a-z_]+)\"");
  const std::string list = policy.substr(a, b - a);
  for (auto it = std::sregex_iterator(list.begin(), list.end(), quoted); it != std::sregex_iterator(); ++it) {
    from_policy.insert((*it)[1]);
  }
  EXPECT_GE(from_code.size(), 11U);
  EXPECT_EQ(from_policy, from_code);
}

TEST(Keystore, TheReadmeShowsThePolicyAsItIs) {
  // README "DDS Security" renders the policy (topics x identities); it must
  // be the tool's rendering of the policy in the repository, to the byte.
  const auto dir = fresh_dir("mao-security", "table");
  const auto r = keystore("table", dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| `mao_command` | W | R |"), std::string::npos) << r.output;
  EXPECT_NE(slurp(kSource + "/README.md").find(r.output), std::string::npos)
      << "README's policy table differs from `deploy/mao-keystore table`:\n" << r.output;
  fs::remove_all(dir);
}

TEST(Keystore, PermissionsFollowThePolicyAndAreSignedByTheCa) {
  const auto dir = fresh_dir("mao-security", "permissions");
  const auto ks = make_keystore(dir, "ks");
  // By the policy table (README, "DDS Security"): only the controller may
  // publish mao_command, only operators mao_operator_command; each service
  // publishes its own status.
  const std::set<std::string> services{"controller", "actuator", "sensor-bridge", "homology", "scenario-player"};
  for (const auto& entry : fs::directory_iterator(ks / "identities")) {
    const std::string name = entry.path().filename();
    const auto publish = granted(entry.path() / "permissions.xml", "publish");
    EXPECT_EQ(publish.count("mao_command"), name == "controller" ? 1U : 0U) << name;
    EXPECT_EQ(publish.count("mao_operator_command"), name.rfind("operator-", 0) == 0 ? 1U : 0U) << name;
    EXPECT_EQ(publish.count("mao_status"), services.count(name)) << name;
    // The read-only identities (role observer) publish nothing at all.
    if (name == "monitor" || name == "recorder" || name == "console-viewer") {
      EXPECT_TRUE(publish.empty()) << name << " may publish " << publish.size() << " topic(s)";
    }
    // mao_status only in the identity's own partition (status_partition.hpp:
    // "<telescope>.status.<service>"), every other topic in every partition;
    // each service reads every partition.
    for (const auto& g : grants(entry.path() / "permissions.xml", "publish")) {
      const std::set<std::string> own{"*.status." + name};
      EXPECT_EQ(g.partitions, g.topics.count("mao_status") ? own : std::set<std::string>{"*"}) << name;
      if (g.topics.count("mao_status")) {
        EXPECT_EQ(g.topics.size(), 1U) << name;
      }
    }
    for (const auto& g : grants(entry.path() / "permissions.xml", "subscribe")) {
      EXPECT_EQ(g.partitions, std::set<std::string>{"*"}) << name;
    }
    // Signed by the keystore's CA (S/MIME, clear text), and the certificate too.
    const auto verify = run_command_logged(
        "openssl", "smime -verify -text -CAfile '" + (ks / "ca/ca.cert.pem").string() + "' -in '" +
                       (entry.path() / "permissions.p7s").string() + "' -out /dev/null",
        dir / "verify.log");
    EXPECT_EQ(verify.exit_code, 0) << name << ": " << verify.output;
    const auto subject = run_command_logged(
        "openssl", "x509 -noout -subject -in '" + (entry.path() / "cert.pem").string() + "'", dir / "subject.log");
    EXPECT_NE(subject.output.find("CN = " + name), std::string::npos) << subject.output;
  }
  EXPECT_EQ(granted(ks / "identities/controller/permissions.xml", "publish"),
            (std::set<std::string>{"mao_command", "mao_telemetry", "mao_status", "mao_operator_ack"}));
  EXPECT_EQ(granted(ks / "identities/actuator/permissions.xml", "subscribe"),
            (std::set<std::string>{"mao_command", "mao_status", "mao_operator_command", "mao_fault"}));
  const std::string permissions = slurp(ks / "identities/controller/permissions.xml");
  EXPECT_NE(permissions.find("<partitions><partition>*</partition></partitions>"), std::string::npos);
  EXPECT_NE(permissions.find("<min>130</min><max>139</max>"), std::string::npos);
  const std::string governance = slurp(ks / "governance.xml");
  EXPECT_NE(governance.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(governance.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(governance.find("<discovery_protection_kind>ENCRYPT"), std::string::npos);
  // The Cyclone fragment holds only Domain/Security, naming this keystore's files.
  const std::string fragment = slurp(ks / "controller.xml");
  EXPECT_NE(fragment.find("file:" + (ks / "identities/controller/permissions.p7s").string()), std::string::npos);
  EXPECT_EQ(fragment.find("<General>"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Keystore, ABadPolicyOrAMissingCaIsRefusedNamingIt) {
  const auto dir = fresh_dir("mao-security", "bad-policy");
  const std::string base = slurp(kPolicy);
  const auto refused = [&](const std::string& label, const std::string& policy_text, const std::string& expected) {
    const fs::path policy = dir / (label + ".toml");
    std::ofstream(policy) << policy_text;
    const auto r = keystore("create '" + (dir / label).string() + "' --policy '" + policy.string() + "'", dir,
                            label + ".log");
    EXPECT_EQ(r.exit_code, 2) << label << ": " << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << label << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / label / "ca")) << label << ": a CA was made from a refused policy";
  };
  refused("unknown-topic", base + "\n[identity.spy]\nsubscribe = [\"mao_secrets\"]\n",
          "identity.spy.subscribe: unknown topic 'mao_secrets'");
  refused("unknown-role", base + "\n[identity.spy]\nroles = [\"admin\"]\n", "identity.spy.roles: unknown role 'admin'");
  refused("unknown-key", base + "\n[identity.spy]\nwrite = [\"mao_command\"]\n", "identity.spy.write: unknown key");
  refused("grants-nothing", base + "\n[identity.spy]\n", "identity.spy: grants nothing");
  // An identity not in the policy, and a keystore without its CA.
  const auto ks = make_keystore(dir, "ks", "monitor");
  auto r = keystore("identity '" + ks.string() + "' operator-mallory", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("identity 'operator-mallory' is not in the policy"), std::string::npos) << r.output;
  r = keystore("identity '" + (dir / "nowhere").string() + "' monitor", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no CA"), std::string::npos) << r.output;
  r = keystore("identity '" + ks.string() + "' monitor --not-before 2026-01-02T00:00:00 --not-after 2026-01-01T00:00:00",
               dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("is not after --not-before"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(DdsSecurity, AServiceUnderAnIdentityWithoutItsGrantsExitsFourNamingTheTopic) {
  // mao-controller run under the homology model's identity: its shell's
  // status writer, in the controller's status partition, is refused (-13);
  // the service says so and exits 4, not 2.
  const auto dir = fresh_dir("mao-security", "no-grant");
  const auto ks = make_keystore(dir, "ks", "homology");
  const auto r = run_as(secured_uri(ks, "homology"), "mao-controller",
                        "--domain 132 --profile nobeyama45m-paper --enable", dir / "controller.log");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("refused by DDS Security (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)"), std::string::npos)
      << r.output;
  // Its shell's status writer is the first refused: the controller's status
  // partition is not the homology identity's (status_partition.hpp).
  EXPECT_NE(r.output.find("creating writer on mao_status in partition nobeyama45m.status.controller: refused"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

// A forger's output and exit code (tests/integration/forger.cpp).
Outcome forge(const std::string& uri, int domain, const std::string& args, const fs::path& log) {
  return run_as(uri, "mao-test-forger", "--domain " + std::to_string(domain) + " " + args, log);
}

const mao_msg_ComponentStatus* fresh_status(TestBus& bus, const std::string& component) {
  bus.statuses.clear();
  bus.poll_until([&] { return bus.latest_status(component) != nullptr; }, 3.0);
  return bus.latest_status(component);
}

TEST(DdsSecurity, ForgedParticipantsAreRefusedAndTheActuatorCountsNoForgedCommand) {
  // The actuator (simulated drive) runs secured, alone: every mao_command
  // that reaches it counts in samples_in (the positive control at the end
  // shows it). The test's participant is the operator identity.
  const int domain = 131;
  const auto dir = fresh_dir("mao-security", "forgers");
  const auto logs = log_dir("security-forgers");
  const auto ks = make_keystore(dir, "ks");
  ::setenv("CYCLONEDDS_URI", secured_uri(ks, "operator-on-duty").c_str(), 1);
  TestBus bus(domain);
  auto actuator = start_as(secured_uri(ks, "actuator"), "mao-actuator", service_args(domain, "nobeyama45m-paper"),
                           logs / "actuator.log");
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("actuator") != nullptr; }, 20.0))
      << "the secured actuator did not report; log in " << logs;
  const auto commands_in = [&] {
    const auto* s = fresh_status(bus, "actuator");
    return s == nullptr ? ~0ULL : s->samples_in + s->rejected;
  };

  // 1. No certificate (the plain loopback configuration): it sees nothing,
  //    and its commands, operator commands and status reach no one.
  const std::string plain = loopback_config_uri();
  for (const std::string topic : {"mao_command", "mao_operator_command", "mao_status"}) {
    const auto r = forge(plain, domain, "--write " + topic + " --count 100 --read-s 1.5", logs / ("plain-" + topic));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("wrote 100"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("seen mao_status=0 mao_state=0"), std::string::npos) << r.output;
  }
  EXPECT_EQ(commands_in(), 0U);
  const auto* s = fresh_status(bus, "actuator");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state, mao_msg_STATE_ENABLED) << "a forged DISABLE reached the actuator";
  for (const auto& a : bus.acks) EXPECT_NE(text(a.issuer, sizeof a.issuer), "forger");

  // 2. A valid identity without the grant: the monitor may read mao_command
  //    but not write it; the operator may not write status; the monitor may
  //    not send operator commands (maoctl under its identity neither).
  auto r = forge(secured_uri(ks, "monitor"), domain, "--write mao_command", logs / "monitor-command");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("writer on mao_command: creating writer on mao_command: refused by DDS Security"),
            std::string::npos)
      << r.output;
  r = forge(secured_uri(ks, "operator-on-duty"), domain, "--write mao_status", logs / "operator-status");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("creating writer on mao_status in partition nobeyama45m.status.controller: refused by DDS "
                          "Security"),
            std::string::npos)
      << r.output;
  // Issue 24 item 5: the shipped console account could command (SET_GAINS
  // accepted from "operator-observer"). Every read-only identity - the
  // monitor, the recorder, the console viewer - is refused the operator
  // commands' writer by DDS Security; the console viewer still reads status.
  for (const std::string observer : {"monitor", "recorder", "console-viewer"}) {
    r = run_as(secured_uri(ks, observer), "maoctl", "disable actuator --domain 131", logs / ("maoctl-as-" + observer));
    EXPECT_EQ(r.exit_code, 5) << observer << ": " << r.output;  // "DDS could not be set up"
    EXPECT_NE(r.output.find("mao_operator_command: refused by DDS Security"), std::string::npos)
        << observer << ": " << r.output;
  }
  r = run_as(secured_uri(ks, "console-viewer"), "maoctl", "--expect actuator status --domain 131 --wait 1",
             logs / "maoctl-status-as-console-viewer");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("actuator   ENABLED"), std::string::npos) << r.output;
  EXPECT_EQ(commands_in(), 0U);
  s = fresh_status(bus, "actuator");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state, mao_msg_STATE_ENABLED) << "an observer's DISABLE reached the actuator";

  // 3. Another CA's identity, valid in its own keystore: never authenticated.
  const auto foreign = make_keystore(dir, "foreign", "controller");
  r = forge(secured_uri(foreign, "controller"), domain, "--write mao_command --count 100 --read-s 1.5",
            logs / "foreign-controller");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("seen mao_status=0 mao_state=0"), std::string::npos) << r.output;
  EXPECT_EQ(commands_in(), 0U);
  // The actuator's Cyclone says why (its handshake with the stranger).
  EXPECT_NE(slurp(logs / "actuator.log")
                .find("handshake reply failed: Certificate not valid: error: unable to get local issuer certificate; "
                      "subject: /CN=controller"),
            std::string::npos);

  // 4. An expired certificate of the right CA: refused when it joins.
  fs::copy(ks, dir / "expired", fs::copy_options::recursive);
  const auto x = keystore("identity '" + (dir / "expired").string() +
                              "' controller --not-before 2025-01-01T00:00:00 --not-after 2025-06-01T00:00:00",
                          dir, "expired.log");
  ASSERT_EQ(x.exit_code, 0) << x.output;
  r = forge(secured_uri(dir / "expired", "controller"), domain, "--write mao_command --count 100",
            logs / "expired-controller");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("participant: creating participant: refused by DDS Security"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("Certificate not valid: error: certificate has expired; subject: /CN=controller"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(commands_in(), 0U);

  // The positive controls: the duty operator may command (DISABLE, then
  // ENABLE again), and the controller's own identity is heard.
  r = run_as(secured_uri(ks, "operator-on-duty"), "maoctl", "disable actuator --domain 131",
             logs / "maoctl-as-operator-on-duty");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("actuator: COMPLETED"), std::string::npos) << r.output;
  r = run_as(secured_uri(ks, "operator-on-duty"), "maoctl", "enable actuator --domain 131",
             logs / "maoctl-as-operator-on-duty-enable");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = forge(secured_uri(ks, "controller"), domain, "--write mao_command --count 100 --read-s 1.5",
            logs / "controller");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(commands_in(), 0U) << "the controller's commands did not reach the actuator: the refusals above prove "
                                  "nothing; logs in "
                               << logs;
  EXPECT_EQ(actuator->stop(), 0);
  fs::remove_all(dir);
}

TEST(DdsSecurity, EachIdentityWritesOnlyItsOwnStatus) {
  // A compromised homology identity tries to pass for the controller. The
  // secured controller (its shell reads every peer's status) and the test's
  // bus (the operator's identity, as maoctl and the monitor read) are the
  // readers. Domain 200.
  const int domain = 200;
  const auto dir = fresh_dir("mao-security", "own-status");
  const auto logs = log_dir("security-own-status");
  const auto ks = make_keystore(dir, "ks", "controller,homology,operator-on-duty", "200-209");
  ::setenv("CYCLONEDDS_URI", secured_uri(ks, "operator-on-duty").c_str(), 1);
  TestBus bus(domain);
  auto controller = start_as(secured_uri(ks, "controller"), "mao-controller",
                             service_args(domain, "nobeyama45m-paper"), logs / "controller.log");
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("controller") != nullptr; }, 20.0))
      << "the secured controller did not report; log in " << logs;
  const auto forged_seen = [&] {
    int n = 0;
    for (const auto& st : bus.statuses) n += text(st.host, sizeof st.host) == "forger" ? 1 : 0;
    return n;
  };

  // 1. In the controller's partition: the writer is refused when it is made
  //    (Cyclone checks the writer's partition against the grant, *.status.homology).
  auto r = forge(secured_uri(ks, "homology"), domain, "--write mao_status --status-as controller",
                 logs / "homology-as-controller");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("creating writer on mao_status in partition nobeyama45m.status.controller: refused by DDS "
                          "Security (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)"),
            std::string::npos)
      << r.output;

  // 2. In its own partition, naming the controller: written, and refused by
  //    every reader (0 accepted), the refusal logged with its reason; maoctl
  //    meanwhile shows the real controller only.
  bus.statuses.clear();
  auto forger = start_as(secured_uri(ks, "homology"), "mao-test-forger",
                         {"--domain", std::to_string(domain), "--write", "mao_status", "--status-as", "controller",
                          "--status-partition", "homology", "--count", "300"},  // 3 s at 100 Hz
                         logs / "homology-own-partition.log");
  const auto maoctl = run_as(secured_uri(ks, "operator-on-duty"), "maoctl",
                             "status --domain " + std::to_string(domain) + " --wait 2", logs / "maoctl-status");
  EXPECT_EQ(forger->wait_exit(std::chrono::seconds(15)), 0);
  EXPECT_NE(slurp(logs / "homology-own-partition.log").find("wrote 300"), std::string::npos)
      << "the forger did not write: the refusals below prove nothing";
  bus.poll_until([] { return false; }, 0.5);
  EXPECT_EQ(forged_seen(), 0) << "a status naming the controller from the homology's partition was accepted";
  EXPECT_GT(bus.status_refusals(), 0U) << "the bus never received the forged statuses: nothing was tested";
  EXPECT_NE(bus.last_status_refusal().find("mao_status from partition nobeyama45m.status.homology names service "
                                           "'controller' (host forger, pid 1): not accepted"),
            std::string::npos)
      << bus.last_status_refusal();
  EXPECT_NE(slurp(logs / "controller.log")
                .find("mao_status from partition nobeyama45m.status.homology names service 'controller' (host "
                      "forger, pid 1): not accepted, a service's status is accepted only from its own partition"),
            std::string::npos)
      << "the controller did not log the refusal; log in " << logs;
  EXPECT_EQ(maoctl.output.find("forged"), std::string::npos) << "a row with the forged status's reason: " << maoctl.output;
  EXPECT_NE(maoctl.output.find("status sample(s) refused"), std::string::npos) << maoctl.output;
  EXPECT_NE(maoctl.output.find("controller"), std::string::npos) << maoctl.output;

  // 3. The positive control: its own status, in its own partition, is accepted.
  bus.statuses.clear();
  r = forge(secured_uri(ks, "homology"), domain, "--write mao_status --status-as homology --count 50",
            logs / "homology-own-status");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  bus.poll_until([&] { return forged_seen() > 0; }, 3.0);
  EXPECT_GT(forged_seen(), 0) << "the homology identity's own status was not accepted";
  EXPECT_EQ(controller->stop(), 0);
  fs::remove_all(dir);
}

// Tools open participants and exit; under DDS Security Cyclone's crypto
// thread must be gone before exit() (entity.hpp, DomainParticipant): mao-spy
// crashed there (SIGSEGV, its buffered output lost) in 9 of 30 runs. Each tool
// is run again and again against a secured service: every run exits 0 with
// its whole output on stdout.
TEST(DdsSecurity, ToolsExitCleanlyWithTheirWholeOutputRunAfterRun) {
  const int domain = 132;
  const auto dir = fresh_dir("mao-security", "tools-exit");
  const auto logs = log_dir("security-tools-exit");
  // The loop's four services, each under its identity: a tool's participant
  // has handshakes with each of them in flight when it is done.
  const auto ks = make_keystore(dir, "ks", "controller,actuator,sensor-bridge,homology,monitor,recorder");
  std::vector<std::unique_ptr<ServiceProcess>> services;
  for (const std::string name : {"homology", "controller", "actuator", "sensor-bridge"}) {
    services.push_back(start_as(secured_uri(ks, name), "mao-" + name, service_args(domain, "nobeyama45m-paper"),
                                logs / (name + ".log")));
  }
  const std::string d = std::to_string(domain);
  // `tool args` under `identity`: its exit code and its stdout alone (stderr apart).
  int run = 0;
  auto run_tool_as = [&](const std::string& identity, const std::string& tool, const std::string& args) {
    const fs::path out = logs / (tool + "-" + std::to_string(++run) + ".out");
    const auto r = run_command_logged("bash -c", "\"env CYCLONEDDS_URI='" + secured_uri(ks, identity) + "' " +
                                                     MAO_BINARY_DIR + "/bin/" + tool + " " + args + " 2> '" +
                                                     (logs / (tool + "-" + std::to_string(run) + ".err")).string() + "'\"",
                                      out, 60);
    return Outcome{r.exit_code, slurp(out)};
  };
  // Complete: one JSON document (a cut one does not parse) describing the
  // status type's members (87 lines when the issue saw 0 printed).
  int type_ok = 0, list_ok = 0, echo_ok = 0, monitor_ok = 0, record_ok = 0;
  const int kTypeRuns = 20, kListRuns = 10, kEchoRuns = 10, kToolRuns = 4;
  for (int k = 0; k < kTypeRuns; ++k) {
    const auto r = run_tool_as("monitor", "mao-spy", "--domain " + d + " --wait 15 type mao_status");
    const bool ok = r.exit_code == 0 && nlohmann::json::accept(r.output) &&
                    r.output.find("ComponentStatus") != std::string::npos &&
                    r.output.find("\"writer_incarnation\"") != std::string::npos &&
                    std::count(r.output.begin(), r.output.end(), '\n') > 50;
    type_ok += ok ? 1 : 0;
    EXPECT_TRUE(ok) << "mao-spy type run " << k << ": exit " << r.exit_code << ", "
                    << std::count(r.output.begin(), r.output.end(), '\n') << " lines:\n" << r.output.substr(0, 400);
  }
  for (int k = 0; k < kListRuns; ++k) {
    const auto r = run_tool_as("monitor", "mao-spy", "--domain " + d + " --wait 3 list");
    // Complete: both sections, the service's status topic, and every
    // endpoint row followed by its "matched" line.
    const auto rows = [&](const std::string& what) {
      std::size_t n = 0;
      for (auto at = r.output.find(what); at != std::string::npos; at = r.output.find(what, at + 1)) ++n;
      return n;
    };
    const bool ok = r.exit_code == 0 && r.output.rfind("PARTICIPANTS (", 0) == 0 &&
                    r.output.find("\nTOPICS (") != std::string::npos && r.output.find("  mao_status  [") != std::string::npos &&
                    rows("\n    W ") + rows("\n    R ") == rows("\n        matched ") && rows("\n        matched ") > 0 &&
                    r.output.back() == '\n';
    list_ok += ok ? 1 : 0;
    EXPECT_TRUE(ok) << "mao-spy list run " << k << ": exit " << r.exit_code << ":\n" << r.output.substr(0, 400);
  }
  // echo while samples flow (the actuator's state): exactly --count lines.
  for (int k = 0; k < kEchoRuns; ++k) {
    const auto r = run_tool_as("monitor", "mao-spy", "--domain " + d + " --wait 15 echo mao_state --count 200");
    const bool ok = r.exit_code == 0 && std::count(r.output.begin(), r.output.end(), '\n') == 200 &&
                    r.output.rfind("{\"topic\":\"mao_state\"", 0) == 0 && r.output.back() == '\n';
    echo_ok += ok ? 1 : 0;
    EXPECT_TRUE(ok) << "mao-spy echo run " << k << ": exit " << r.exit_code << ", "
                    << std::count(r.output.begin(), r.output.end(), '\n') << " lines of 200";
  }
  for (int k = 0; k < kToolRuns; ++k) {
    const auto m = run_tool_as("monitor", "mao-monitor", "--domain " + d + " --duration 1.5 --interval 1");
    monitor_ok += m.exit_code == 0 ? 1 : 0;
    EXPECT_EQ(m.exit_code, 0) << "mao-monitor run " << k << ":\n" << m.output.substr(0, 400);
    const auto rec = run_tool_as("recorder", "mao-record",
                                 "--domain " + d + " --duration 1.5 --out '" + (dir / ("record" + std::to_string(k))).string() + "'");
    record_ok += rec.exit_code == 0 && fs::exists(dir / ("record" + std::to_string(k)) / "mao_status.csv") ? 1 : 0;
    EXPECT_EQ(rec.exit_code, 0) << "mao-record run " << k << ":\n" << rec.output.substr(0, 400);
  }
  std::cout << "secured tools: mao-spy type " << type_ok << "/" << kTypeRuns << ", list " << list_ok << "/" << kListRuns
            << ", echo " << echo_ok << "/" << kEchoRuns << ", mao-monitor " << monitor_ok << "/" << kToolRuns << ", mao-record " << record_ok << "/" << kToolRuns
            << " clean exits with their whole output\n";
  for (auto& p : services) EXPECT_EQ(p->stop(), 0) << p->log();
  fs::remove_all(dir);
}

TEST(DdsSecurity, TheSecuredLoopConvergesWithEveryServiceUnderItsOwnIdentity) {
  // The five services, each under its own identity (authenticated,
  // discovery and data encrypted), the test's participant the operator's.
  // One segment of the paper-fast scenario: 10 w1 from 1 s to 3.5 s.
  const int domain = 130;
  const auto dir = fresh_dir("mao-security", "loop");
  const auto logs = log_dir("security-loop");
  const auto ks = make_keystore(dir, "ks");
  std::ofstream(dir / "w1.toml") << "name = \"w1\"\ndescription = \"10 w1 from 1 s to 3.5 s\"\n"
                                     "length_unit = \"arbitrary\"\nduration_s = 4.0\nradiator_count = 5\n"
                                     "[directions]\nw1 = [0.435, 0.302, 0.302, 0.376, 0.698]\n"
                                     "[[disturbance]]\nkind = \"constant\"\nstart_s = 1.0\nend_s = 3.5\n"
                                     "direction = \"w1\"\namplitude = 10.0\n[elevation]\nconstant_deg = 45.0\n";
  ::setenv("CYCLONEDDS_URI", secured_uri(ks, "operator-on-duty").c_str(), 1);
  TestBus bus(domain);
  const auto args = service_args(domain, "nobeyama45m-paper-fast");
  std::vector<std::unique_ptr<ServiceProcess>> services;
  for (const std::string name : {"actuator", "controller", "sensor-bridge"}) {
    services.push_back(start_as(secured_uri(ks, name), "mao-" + name, args, logs / (name + ".log")));
  }
  // The homology model gets its identity from --dds-config (two files, merged
  // as CYCLONEDDS_URI's are), its environment naming the plain configuration.
  services.push_back(start_as(loopback_config_uri(), "mao-homology",
                              plus(args, {"--dds-config", kSource + "/deploy/cyclonedds-loopback.xml," +
                                                              (ks / "homology.xml").string()}),
                              logs / "homology.log"));
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
          if (bus.latest_status(c) == nullptr) return false;
        }
        return true;
      },
      30.0))
      << "the secured services did not all report within 30 s; logs in " << logs;
  auto player = start_as(secured_uri(ks, "scenario-player"), "mao-scenario-player",
                         plus(args, {"--scenario", (dir / "w1.toml").string(), "--start-delay", "0.5"}),
                         logs / "scenario-player.log");
  // Meanwhile a participant without a certificate writes EPL samples (1 mm
  // on every feed) and operator commands (DISABLE, SET_DRY_RUN 0) to every
  // component: none may reach a service.
  bus.poll_for(1.0);
  const std::string plain = loopback_config_uri();
  auto epl_forger = start_as(plain, "mao-test-forger", {"--domain", "130", "--write", "mao_epl", "--count", "200"},
                             logs / "forger-epl.log");
  auto command_forger = start_as(plain, "mao-test-forger",
                                 {"--domain", "130", "--write", "mao_operator_command", "--count", "100"},
                                 logs / "forger-operator-command.log");
  bus.poll_until([&] { return !player->running(); }, 20.0);
  bus.poll_for(0.3);
  EXPECT_NE(slurp(logs / "forger-epl.log").find("wrote 200"), std::string::npos) << "the forger did not write";
  const auto run = trajectory(bus.telemetry, scenario_offset_ns(bus.disturbances));
  ASSERT_GT(run.size(), 300U) << "closed-loop telemetry samples (100 Hz for 4 s); logs in " << logs;
  // Settled at the end of the segment (as DistributedLoop.PaperScenario...:
  // numpy's u = -M+ 10 w1, tolerance 2e-3).
  EXPECT_LT(mean_over(run, 3.15, 3.45, &Point::xi).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT((mean_over(run, 3.15, 3.45, &Point::u) - v2(-2.526419492061, -0.61348807051)).cwiseAbs().maxCoeff(), 2e-3);
  for (const char* c : {"homology", "actuator", "controller", "sensor-bridge"}) {
    const auto* st = bus.latest_status(c);
    ASSERT_NE(st, nullptr) << c;
    EXPECT_EQ(st->state, mao_msg_STATE_ENABLED) << c << ": " << st->reason;
  }
  // A forged EPL sample that reached the controller would be refused as a
  // second writer's and reported (README, Safety): it never got there.
  const std::string detail = bus.latest_status("controller")->detail;
  EXPECT_EQ(detail.find("second_epl_writer"), std::string::npos) << detail;
  EXPECT_FALSE(std::regex_search(detail, std::regex("second_writer=[1-9]"))) << detail;
  for (const auto& a : bus.acks) EXPECT_NE(text(a.issuer, sizeof a.issuer), "forger");
  for (auto& p : services) EXPECT_EQ(p->stop(), 0) << p->log();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::testing
