// Campaign files: the shipped ones parse; each kind of mistake is refused
// naming the file, the key, the value and the reason.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "campaign_file.hpp"
#include "config/config_error.hpp"
#include "config/loader.hpp"

namespace mao::campaign {
namespace {

namespace fs = std::filesystem;

const fs::path kCampaigns = fs::path(MAO_SOURCE_DIR) / "deploy" / "campaigns";

// A campaign text in the shipped folder (so its relative scenario paths resolve).
std::string error_of(const std::string& text) {
  try {
    parse_campaign(text, kCampaigns / "test-campaign.toml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kHead = "name = \"t\"\nlength_unit = \"arbitrary\"\n";
const std::string kScenario =
    "[[scenario]]\nname = \"s\"\nscenario = \"scenarios/sensor-silent.toml\"\nprofile = "
    "\"profiles/campaign-paper-fast.toml\"\nrate_hz = 100\n";

TEST(CampaignFile, TheShippedCampaignsParse) {
  const auto short_campaign = load_campaign(kCampaigns / "short.toml");
  EXPECT_EQ(short_campaign.name, "short");
  EXPECT_GE(short_campaign.scenarios.size(), 8u);
  const auto standard = load_campaign(kCampaigns / "standard.toml");
  EXPECT_GT(standard.scenarios.size(), short_campaign.scenarios.size());
  for (const auto& s : standard.scenarios) {
    EXPECT_TRUE(fs::is_regular_file(s.scenario_file)) << s.scenario_file;
    EXPECT_TRUE(fs::is_regular_file(s.profile)) << s.profile;
  }
}

TEST(CampaignFile, EveryShippedScenarioLoadsWithItsProfileAndHasItsFault) {
  for (const char* file : {"short.toml", "standard.toml"}) {
    for (const auto& s : load_campaign(kCampaigns / file).scenarios) {
      const auto profile = config::load_profile(s.profile);
      const auto scenario = config::load_scenario(s.scenario_file.string(), profile);
      EXPECT_EQ(scenario.faults().size(), 1u) << s.scenario_file;
    }
  }
}

TEST(CampaignFile, ExpectationsOverTheDefaultsAndInUnits) {
  const auto c = parse_campaign(kHead.substr(0, kHead.find("length_unit")) + "length_unit = \"mm\"\n" +
                                    "[defaults]\njump_max = 0.5\nrecovery_time_s = 2\n" + kScenario +
                                    "[scenario.expect]\nholds = \"controller\"\njump_max = 0.25\n"
                                    "honest = { controller = \"input_late=1\" }\n"
                                    "end_states = { controller = [\"ENABLED\", \"FAULT\"] }\n"
                                    "[[scenario.expect.accounting]]\nsent = \"sensor-bridge.samples_out\"\n"
                                    "received = \"controller.samples_in\"\ncounted = [\"controller.detail.dropped\"]\n"
                                    "tolerance = 1\n",
                                kCampaigns / "x.toml");
  ASSERT_EQ(c.scenarios.size(), 1u);
  const auto e = expectations_for(c.scenarios[0].expect, 0.01, 0.2, c.delivery_allowance_s);
  EXPECT_EQ(e.holds, "controller");
  EXPECT_DOUBLE_EQ(e.hold_bound_s, 0.015);    // 1.5 T
  EXPECT_DOUBLE_EQ(e.jump_max_m, 0.25e-3);    // the scenario's, in mm
  EXPECT_DOUBLE_EQ(e.recovery_time_s, 2.0);   // the default's
  EXPECT_DOUBLE_EQ(e.honesty_grace_s, 0.22);  // 2 T + heartbeat
  ASSERT_EQ(e.accounting.size(), 1u);
  EXPECT_EQ(e.accounting[0].counted[0].field, "detail.dropped");
  ASSERT_EQ(e.end_states.size(), 1u);
  EXPECT_EQ(e.end_states[0].allowed.size(), 2u);
}

TEST(CampaignFile, MistakesAreRefusedNamingTheKey) {
  EXPECT_NE(error_of(kHead).find("scenario"), std::string::npos) << "no scenario";
  EXPECT_NE(error_of(kHead + kScenario + "colour = 1\n").find("scenario[0].colour = 1: unknown key"), std::string::npos)
      << error_of(kHead + kScenario + "colour = 1\n");
  EXPECT_NE(error_of(kHead + kScenario + "[scenario.expect]\nholds = \"everyone\"\n").find("scenario[0].expect.holds"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + kScenario + "[scenario.expect]\njump_max = -1\n").find("must be >= 0"), std::string::npos);
  const auto bad_counter = error_of(kHead + kScenario +
                                    "[[scenario.expect.accounting]]\nsent = \"bridge\"\nreceived = \"controller.samples_in\"\n");
  EXPECT_NE(bad_counter.find("expected component.field"), std::string::npos) << bad_counter;
  const auto bad_regex = error_of(kHead + kScenario + "[scenario.expect]\nhonest = { controller = \"(\" }\n");
  EXPECT_NE(bad_regex.find("not a regular expression"), std::string::npos) << bad_regex;
  const auto bad_state = error_of(kHead + kScenario + "[scenario.expect]\nend_states = { controller = [\"LOST\"] }\n");
  EXPECT_NE(bad_state.find("'LOST' is not a lifecycle state"), std::string::npos) << bad_state;
  std::string missing = kScenario;
  missing.replace(missing.find("sensor-silent"), 13, "no-such-file");
  EXPECT_NE(error_of(kHead + missing).find("no scenario file"), std::string::npos);
  EXPECT_NE(error_of(kHead + kScenario + kScenario).find("a second scenario of this name"), std::string::npos);
  std::string zero_rate = kScenario;
  zero_rate.replace(zero_rate.find("rate_hz = 100"), 13, "rate_hz = 0");
  EXPECT_NE(error_of(kHead + zero_rate).find("scenario[0].rate_hz = 0: must be in (0, 1000] Hz"), std::string::npos)
      << error_of(kHead + zero_rate);
  EXPECT_NE(error_of("name = \"t\"\nlength_unit = \"furlong\"\n").find("length_unit"), std::string::npos);
  EXPECT_NE(error_of("name = \"t\"\nlength_unit = [\n").find("test-campaign.toml:"), std::string::npos);
  EXPECT_THROW(load_campaign(kCampaigns), config::ConfigError);  // a directory
  // A site: a file relative to the campaign's folder, and the simulated sensor and drive only.
  const auto no_site = error_of(kHead + kScenario + "site = \"../sites/nowhere.toml\"\n");
  EXPECT_NE(no_site.find("scenario[0].site"), std::string::npos) << no_site;
  EXPECT_NE(no_site.find("no site file"), std::string::npos) << no_site;
  const auto site_with_correlator =
      error_of(kHead + kScenario + "sensor = \"correlator\"\nsite = \"../sites/netns-test.toml\"\n");
  EXPECT_NE(site_with_correlator.find("runs the simulated sensor and drive"), std::string::npos) << site_with_correlator;
}

TEST(CampaignFile, TheNetworkScenariosRunOnTheTestSitesHosts) {
  const auto standard = load_campaign(kCampaigns / "standard.toml");
  int network = 0;
  for (const auto& s : standard.scenarios) {
    if (s.name.rfind("network-", 0) != 0) {
      EXPECT_TRUE(s.site.empty()) << s.name;
      continue;
    }
    ++network;
    EXPECT_EQ(s.site, (fs::path(MAO_SOURCE_DIR) / "deploy" / "sites" / "netns-test.toml").lexically_normal()) << s.name;
  }
  EXPECT_EQ(network, 2);
}

}  // namespace
}  // namespace mao::campaign
