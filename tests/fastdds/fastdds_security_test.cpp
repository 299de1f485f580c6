// Secured Fast DDS 2.9 against secured Cyclone DDS 0.10 services (issue 24
// item 11; README "Fast DDS (a second vendor)"), domain 146, keystores made
// here by deploy/mao-keystore (no key is committed).
//
// Which participant sends the handshake request is fixed by the GUIDs (the
// smaller one), and a secured GUID prefix comes from the certificate's
// subject name (`mao-keystore list` prints it; checked here against the
// prefix Fast DDS itself reports). Fast DDS 2.9.1 always proposes
// DH+MODP-2048-256 with the key as raw big-endian bytes; Cyclone 0.10 reads
// that key as an ASN.1 INTEGER and refuses it ("Failed to convert octet
// sequence to ASN1 integer"). When Cyclone starts, it proposes
// ECDH+prime256v1-CEUM, which both read alike. So:
//  - the monitor identity (prefix larger than homology's and the scenario
//    player's): the Fast DDS reader decodes both services' topics, every run,
//    with EC (the keystore's default) and with RSA keys;
//  - the recorder identity (larger than homology's, smaller than the
//    scenario player's): homology's topic arrives, the scenario player's do
//    not, and the scenario player logs the ASN.1 refusal. The key type
//    changes nothing;
//  - operator-on-duty (larger than the controller's): a Fast DDS command to
//    the secured controller is COMPLETED.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../unit/tool_run.hpp"
#include "mao.h"  // idlc's C types: the enum values
#include "service_process.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kDomain = 146;
const std::string kSource = MAO_SOURCE_DIR;
const char* const kAsn1Refusal = "Failed to convert octet sequence to ASN1 integer";

// Samples per topic and per status-reporting service in a fastdds_peer read log.
struct Seen {
  std::map<std::string, int> topic, status_of;
  std::string guid;  // as Fast DDS prints it, dots removed
};

Seen parse_read(const std::string& text) {
  Seen s;
  std::istringstream in(text);
  std::string line;
  const std::regex status("^mao_status\t.*\tservice=([a-z-]+)\t");
  const std::regex guid("^guid ([0-9a-f.]+)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, guid)) {
      for (char c : m[1].str()) {
        if (c != '.') s.guid.push_back(c);
      }
      continue;
    }
    const auto tab = line.find('\t');
    if (tab == std::string::npos || line.rfind("mao_", 0) != 0) continue;
    ++s.topic[line.substr(0, tab)];
    if (std::regex_search(line, m, status)) ++s.status_of[m[1]];
  }
  return s;
}

// identity -> GUID prefix (12 hex digits), from `mao-keystore list`.
std::map<std::string, std::string> prefixes(const std::string& list) {
  std::map<std::string, std::string> out;
  const std::regex row("^([a-z-]+): .* guid prefix ([0-9a-f]{12})$");
  std::istringstream in(list);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, row)) out[m[1]] = m[2];
  }
  return out;
}

class SecuredServices {
 public:
  SecuredServices(const fs::path& ks, const fs::path& logs) {
    for (const std::string name : {"homology", "scenario-player", "controller"}) {
      const std::string uri = loopback_config_uri() + ",file://" + (ks / (name + ".xml")).string();
      ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
      services_.push_back(std::make_unique<ServiceProcess>(
          "mao-" + name,
          std::vector<std::string>{"--domain", std::to_string(kDomain), "--profile", "nobeyama45m-paper",
                                   "--sample-interval", "0.01", "--enable", "--heartbeat", "0.2"},
          logs / (name + ".log"), 120));
    }
    use_loopback_dds();
  }
  ~SecuredServices() {
    for (auto& s : services_) s->stop();
  }
  // 0 homology, 1 scenario player, 2 controller.
  const fs::path& log(int i) const { return services_[i]->log(); }
  SecuredServices(const SecuredServices&) = delete;
  SecuredServices& operator=(const SecuredServices&) = delete;

 private:
  std::vector<std::unique_ptr<ServiceProcess>> services_;
};

// fastdds_peer read for 6 s under `identity`: its output.
std::string secured_read(const fs::path& ks, const std::string& identity, const fs::path& log) {
  ServiceProcess peer("fastdds_peer",
                      {"read", "--domain", std::to_string(kDomain), "--seconds", "6", "--keystore", ks.string(),
                       "--identity", identity},
                      log, 30);
  EXPECT_EQ(peer.wait_exit(20s), 0) << slurp(log);
  return slurp(log);
}

class FastDdsSecurity : public ::testing::TestWithParam<std::string> {};

TEST_P(FastDdsSecurity, CycloneStartsTheHandshakeWithTheLargerGuidFastDdsPeerAndDataFlowsTheOtherWayItFails) {
  const std::string key = GetParam();
  const fs::path dir = fresh_dir("mao-fastdds-security", key);
  const fs::path logs = fs::path(MAO_BINARY_DIR) / "test-logs" / ("fastdds-security-" + key);
  fs::remove_all(logs);
  fs::create_directories(logs);
  const fs::path ks = dir / "ks";
  auto r = run_command_logged(kSource + "/deploy/mao-keystore",
                              "create '" + ks.string() + "' --key " + key + " --domains 146-146" +
                                  " --only homology,scenario-player,controller,monitor,recorder,operator-on-duty",
                              logs / "keystore-create.log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_command_logged(kSource + "/deploy/mao-keystore", "list '" + ks.string() + "'", logs / "keystore-list.log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto prefix = prefixes(r.output);
  ASSERT_EQ(prefix.size(), 6u) << r.output;
  // The orders the two cases rest on (fixed by the names CN=<identity>).
  ASSERT_GT(prefix.at("monitor"), prefix.at("homology"));
  ASSERT_GT(prefix.at("monitor"), prefix.at("scenario-player"));
  ASSERT_GT(prefix.at("recorder"), prefix.at("homology"));
  ASSERT_LT(prefix.at("recorder"), prefix.at("scenario-player"));
  ASSERT_GT(prefix.at("operator-on-duty"), prefix.at("controller"));

  SecuredServices services(ks, logs);
  std::this_thread::sleep_for(1s);  // both services' participants up

  // The monitor identity: both services initiate; every run reads both.
  constexpr int kRuns = 3;
  for (int run = 1; run <= kRuns; ++run) {
    const auto log = logs / ("monitor-" + std::to_string(run) + ".log");
    const Seen s = parse_read(secured_read(ks, "monitor", log));
    EXPECT_EQ(s.guid.substr(0, 12), prefix.at("monitor")) << "Fast DDS's own GUID prefix; " << log;
    // 100 Hz for ~6 s less the handshake: at least 1 s of each 100 Hz stream,
    // and status (5 Hz) from both services.
    EXPECT_GE(s.topic.count("mao_homology") ? s.topic.at("mao_homology") : 0, 100) << "run " << run << "; " << log;
    EXPECT_GE(s.topic.count("mao_disturbance") ? s.topic.at("mao_disturbance") : 0, 100) << "run " << run << "; " << log;
    EXPECT_GE(s.topic.count("mao_elevation") ? s.topic.at("mao_elevation") : 0, 100) << "run " << run << "; " << log;
    EXPECT_GE(s.status_of.count("homology") ? s.status_of.at("homology") : 0, 5) << "run " << run << "; " << log;
    EXPECT_GE(s.status_of.count("scenario-player") ? s.status_of.at("scenario-player") : 0, 5)
        << "run " << run << "; " << log;
  }
  EXPECT_EQ(slurp(services.log(1)).find(kAsn1Refusal), std::string::npos)
      << "the scenario player refused a handshake with the monitor identity";

  // The recorder identity: Fast DDS starts with the scenario player and fails.
  const auto log = logs / "recorder.log";
  const Seen s = parse_read(secured_read(ks, "recorder", log));
  EXPECT_EQ(s.guid.substr(0, 12), prefix.at("recorder")) << log;
  EXPECT_GE(s.topic.count("mao_homology") ? s.topic.at("mao_homology") : 0, 100) << log;
  EXPECT_EQ(s.topic.count("mao_disturbance"), 0u) << "the known failure went away: update README \"Fast DDS\"; " << log;
  EXPECT_EQ(s.status_of.count("scenario-player"), 0u) << log;
  EXPECT_NE(slurp(services.log(1)).find(kAsn1Refusal), std::string::npos) << services.log(1);
  EXPECT_EQ(slurp(services.log(0)).find(kAsn1Refusal), std::string::npos) << services.log(0);

  // A Fast DDS operator console: CMD_STATUS to the secured controller,
  // acknowledged COMPLETED (fastdds_peer exits 0).
  const auto command_log = logs / "operator-command.log";
  ServiceProcess command("fastdds_peer",
                         {"command", "--domain", std::to_string(kDomain), "--service", "controller", "--kind",
                          std::to_string(static_cast<int>(mao_msg_CMD_STATUS)),
                          "--id", "46", "--seconds", "15", "--participant-id", "57", "--keystore", ks.string(),
                          "--identity", "operator-on-duty"},
                         command_log, 30);
  EXPECT_EQ(command.wait_exit(20s), 0) << slurp(command_log);
  EXPECT_NE(slurp(command_log).find("service=controller\tcommand_id=46\tissuer=fastdds-peer\tresult=" +
                                    std::to_string(static_cast<int>(mao_msg_ACK_COMPLETED)) + "\treason=done"),
            std::string::npos)
      << slurp(command_log);
  EXPECT_EQ(slurp(services.log(2)).find(kAsn1Refusal), std::string::npos) << services.log(2);
}

INSTANTIATE_TEST_SUITE_P(Keys, FastDdsSecurity, ::testing::Values("ec", "rsa"));

}  // namespace
}  // namespace mao::testing
