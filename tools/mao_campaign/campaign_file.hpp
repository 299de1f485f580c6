#pragma once
// A campaign file (deploy/campaigns/*.toml): a list of scenarios run one
// after the other through the real services, each with its expectations.
// Read strictly, as the rest of the configuration: an unknown key, a missing
// one, a bad value or choice is a config::ConfigError naming the file, the
// key, the value and the reason. Lengths are in `length_unit` (default the
// first scenario's profile's), converted to metres.
//
//   name = "short"
//   description = "..."
//   length_unit = "arbitrary"          # of the length bounds below
//   delivery_allowance_s = 0.05        # added to time bounds measured at the recorder
//   [defaults]                         # every [scenario.expect] key, for all scenarios
//   jump_max = 1e-3
//   [[scenario]]
//   name = "sensor silent"
//   scenario = "scenarios/silent.toml" # relative to this file; its [[fault]] entries are the faults
//   profile = "nobeyama45m-paper-fast"  # a built-in name, or a .toml path relative to this file
//   rate_hz = 100                      # the loop's rate: --sample-interval 1 / rate
//   duration_s = 10                    # default: the scenario's
//   sensor = "simulated"               # or "correlator" (mao-correlator-emulator over UDP)
//   drive = "simulated"                # or "cosmos" (mao-cosmos-emulator over TCP)
//   site = "../sites/netns-test.toml"  # run on the site's hosts as network namespaces
//                                      # (relative to this file; needed by network faults)
//   [scenario.expect]
//   holds = "controller"               # or "actuator"; none: the loop is not expected to hold
//   hold_bound_s = 0.015               # default 1.5 T (controller), 2 T (actuator)
//   jump_max = 1e-3                    # |du| across hold / resume / restart / feed-set change
//   recovery_time_s = 1.0
//   recovery_tolerance = 5e-3
//   honesty_grace_s = 0.2              # default 2 T + the heartbeat
//   honest = { controller = "input_late=1|holding=1" }
//   end_states = { controller = ["ENABLED", "FAULT"] }
//   [[scenario.expect.accounting]]
//   sent = "sensor-bridge.samples_out"
//   received = "controller.samples_in"
//   counted = ["controller.rejected"]
//   tolerance = 2

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "checkers.hpp"

namespace mao::campaign {

// What a scenario's expectations say before the loop's period fixes the
// defaults (optional: not stated).
struct ExpectSpec {
  std::optional<std::string> holds;
  std::optional<double> hold_bound_s, jump_max_m, recovery_time_s, recovery_tolerance_m, honesty_grace_s;
  std::optional<std::vector<HonestyRule>> honesty;
  std::optional<std::vector<EndStateRule>> end_states;
  std::optional<std::vector<AccountingRule>> accounting;
};

struct CampaignScenario {
  std::string name;
  std::filesystem::path scenario_file;  // resolved against the campaign file's folder
  std::string profile;
  double rate_hz = 0.0;
  std::optional<double> duration_s;
  std::string sensor = "simulated";  // simulated | correlator
  std::string drive = "simulated";   // simulated | cosmos
  std::filesystem::path site;        // empty: every process on loopback
  ExpectSpec expect;                 // the scenario's over the campaign's [defaults]
};

struct Campaign {
  std::string name, description;
  std::filesystem::path file;
  std::string length_unit;
  double delivery_allowance_s = 0.05;
  std::vector<CampaignScenario> scenarios;
};

// Throws config::ConfigError.
Campaign load_campaign(const std::filesystem::path& path);
Campaign parse_campaign(const std::string& text, const std::filesystem::path& path);

// The expectations of a scenario for a loop of period T (s) and status
// heartbeat (s): the stated values, else the defaults named in the header.
Expectations expectations_for(const ExpectSpec& spec, double period_s, double heartbeat_s, double delivery_allowance_s);

}  // namespace mao::campaign
