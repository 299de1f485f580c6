#pragma once
// mao-campaign's runner: each scenario of a campaign through the real
// services as processes, recorded, judged.
//
// Per scenario, in OUT/<k>-<name>/:
//   1. mao-record (every topic, record/), then mao-homology, mao-actuator,
//      mao-controller, mao-sensor-bridge (and mao-correlator-emulator /
//      mao-cosmos-emulator where the scenario's sensor / drive says so), all
//      on the scenario's own DDS domain with the loopback-only configuration
//      (CYCLONEDDS_URI), `--enable`; logs in logs/.
//   2. mao-scenario-player plays the scenario file, whose [[fault]] entries
//      it publishes on mao_fault for the simulated parts to apply.
//   3. The runner applies the runner's faults at their scenario times:
//      process-kill (kill -9, restarted at the end), process-stop and
//      homology-silent (SIGSTOP / SIGCONT), second-instance (another
//      instance of the role, stopped at the end), network-partition (the
//      host's link down, up at the end) and network-bandwidth (tbf on the
//      host's link, removed at the end).
//   A scenario with a `site` runs every process in its site host's network
//   namespace (site_hosts.hpp: mao-site's configurations, deploy/hosts-netns.sh;
//   the runner's own participant on the recorder's host), the namespaces
//   removed at its end; needs root and ip(8), else it is SKIPPED, saying so.
//   A network fault needs a site.
//   4. Everything is stopped in the loop's order (player, bridge, homology,
//      controller, actuator, emulators, recorder last), each with SIGTERM
//      then SIGKILL after 5 s; nothing is left running, also on an error or
//      Ctrl-C (SIGINT / SIGTERM to the runner: the scenario in progress is
//      stopped and reported as interrupted).
//   5. mao-sim runs the same scenario at the same step (sim/run.csv): the
//      reference, with the sensor / drive faults applied as the services do.
//   6. The checkers judge the record (checkers.hpp); figure.png shows u
//      against mao-sim with the fault windows shaded.
// Then OUT/report.md and OUT/report.csv for the campaign.

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "campaign_file.hpp"
#include "campaign_report.hpp"

namespace mao::campaign {

struct RunnerOptions {
  std::filesystem::path bin_dir;     // the mao-* binaries
  std::filesystem::path out_dir;
  std::filesystem::path dds_config;  // the loopback-only Cyclone configuration
  std::filesystem::path netns_script;  // deploy/hosts-netns.sh (network faults on a site's hosts)
  int domain_first = 110;            // scenario k runs on domain_first + k % domain_count
  int domain_count = 10;
  double heartbeat_s = 0.2;          // the services' status heartbeat
  double settle_s = 1.5;             // services started -> the player started
  std::string telescope = "nobeyama45m";
  bool plot = true;
  std::vector<std::string> only;     // scenario names to run; empty: all
};

// Set by the runner's SIGINT / SIGTERM handler (install_signal_handlers).
extern std::atomic<bool> g_interrupted;
void install_signal_handlers();

// Runs every scenario; never leaves a process running. Throws only for an
// output folder that cannot be made.
std::vector<ScenarioOutcome> run_campaign(const Campaign& campaign, const RunnerOptions& options, std::ostream& log);

int run_mao_campaign(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mao::campaign
