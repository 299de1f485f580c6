// mao-campaign through the real services (loopback DDS, domains 110-119):
// the short campaign passes, a campaign whose expectation the loop does not
// meet fails naming the invariant and its measured value, an interrupted
// run leaves no process behind, and the standard campaign's network faults
// run on the hosts of a site made as network namespaces (root and ip(8)).

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "../unit/tool_run.hpp"
#include "campaign_record.hpp"
#include "service_process.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

const std::string kCampaigns = std::string(MAO_SOURCE_DIR) + "/deploy/campaigns";

// Processes whose command line names `marker`: the campaign's profiles are
// on every service's and mao-sim's (only these tests use them), the output
// folder on the recorder's.
int processes_naming(const std::string& marker) {
  int found = 0;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const auto name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos || name == std::to_string(::getpid())) continue;
    std::ifstream in(entry.path() / "cmdline", std::ios::binary);
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmdline.find(marker) != std::string::npos && cmdline.find("campaign_test") == std::string::npos) ++found;
  }
  return found;
}

TEST(Campaign, ShortCampaignPassesThroughTheRealServices) {
  const auto dir = fresh_dir("mao-campaign", "short");
  const auto started = std::chrono::steady_clock::now();
  const auto r = run_tool_logged("mao-campaign",
                                 kCampaigns + "/short.toml --domain 110 --domains 8 --out " + (dir / "out").string(),
                                 dir / "campaign.log", 290);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::cout << r.output << "wall " << wall << " s\n";
  EXPECT_EQ(r.exit_code, 0) << "the short campaign failed; report " << (dir / "out" / "report.md");
  const auto report = slurp(dir / "out" / "report.md");
  EXPECT_NE(report.find("Result: **PASS**"), std::string::npos) << report;
  // Every scenario has its row, its record, the reference and its figure.
  for (const char* s : {"feed-invalid", "sensor-silent", "kill-controller", "stop-controller", "second-controller"}) {
    EXPECT_NE(report.find("| " + std::string(s) + " |"), std::string::npos) << s;
  }
  int scenarios = 0;
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    if (!e.is_directory()) continue;
    ++scenarios;
    EXPECT_TRUE(fs::exists(e.path() / "record" / "mao_command.csv")) << e.path();
    EXPECT_TRUE(fs::exists(e.path() / "sim" / "run.csv")) << e.path();
    EXPECT_TRUE(fs::exists(e.path() / "figure.png")) << e.path();
  }
  EXPECT_GE(scenarios, 8);
  const auto csv = slurp(dir / "out" / "report.csv");
  EXPECT_EQ(csv.find(",fail,"), std::string::npos) << csv;
  EXPECT_EQ(processes_naming((dir / "out").string()) + processes_naming(kCampaigns + "/profiles/"), 0)
      << "a process of the campaign is still running";
  EXPECT_LT(wall, 300.0) << "the short campaign must stay within 5 minutes";
  fs::remove_all(dir);
}

TEST(Campaign, AnExpectationTheLoopDoesNotMeetFailsWithItsMeasuredValue) {
  // A frozen feed at constant disturbance changes nothing the controller can
  // see: it must not hold. Expecting a hold within 1.5 T must fail with the
  // measured time of the last command in the window (about the whole 1 s).
  const auto dir = fresh_dir("mao-campaign", "failing");
  {
    std::ofstream c(dir / "failing.toml");
    c << "name = \"failing\"\nlength_unit = \"arbitrary\"\n[[scenario]]\nname = \"frozen-expected-to-hold\"\n"
      << "scenario = \"" << kCampaigns << "/scenarios/feed-frozen.toml\"\n"
      << "profile = \"" << kCampaigns << "/profiles/campaign-paper-fast.toml\"\nrate_hz = 100\nduration_s = 5\n"
      << "[scenario.expect]\nholds = \"controller\"\njump_max = 0.0\n";
  }
  const auto r = run_tool_logged("mao-campaign", (dir / "failing.toml").string() + " --domain 118 --domains 1 --no-plot --out " +
                                                     (dir / "out").string(),
                                 dir / "campaign.log", 120);
  std::cout << r.output;
  EXPECT_EQ(r.exit_code, 1) << "an unmet expectation must fail the campaign";
  const auto csv = slurp(dir / "out" / "report.csv");
  const auto rows = campaign::split_csv_line(csv.substr(csv.find('\n') + 1));
  const auto header = campaign::split_csv_line(csv.substr(0, csv.find('\n')));
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    return header.size();
  };
  ASSERT_LT(column("hold_measured"), rows.size()) << csv;
  EXPECT_EQ(rows[column("hold")], "fail") << csv;
  EXPECT_GT(std::stod(rows[column("hold_measured")]), 0.9) << "commands went on through the 1 s window";
  EXPECT_EQ(rows[column("limits")], "pass") << csv;
  EXPECT_EQ(processes_naming((dir / "out").string()) + processes_naming(kCampaigns + "/profiles/"), 0);
  fs::remove_all(dir);
}

TEST(Campaign, AnInterruptedCampaignStopsEveryProcess) {
  const auto dir = fresh_dir("mao-campaign", "interrupted");
  ServiceProcess campaign("mao-campaign",
                          {kCampaigns + "/short.toml", "--domain", "119", "--domains", "1", "--no-plot", "--out",
                           (dir / "out").string()},
                          dir / "campaign.log", 60);
  // Into the first scenario: the services and the recorder are up.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (processes_naming((dir / "out").string()) == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_GT(processes_naming((dir / "out").string()), 0) << "the campaign did not start its processes";
  const int rc = campaign.stop();  // SIGTERM, as a Ctrl-C would
  EXPECT_EQ(rc, 130) << slurp(dir / "campaign.log");
  EXPECT_EQ(processes_naming((dir / "out").string()) + processes_naming(kCampaigns + "/profiles/"), 0)
      << "a process of the interrupted campaign is still running";
  EXPECT_NE(slurp(dir / "out" / "report.md").find("interrupted"), std::string::npos);
  fs::remove_all(dir);
}

// The network faults of the standard campaign on deploy/sites/netns-test.toml's
// four hosts as network namespaces: the drive host cut off for 1.8 s (the
// controller holds once the actuator's newest state is older than its
// --actuator-state-max-age, 5 T: its last command within 5 T + T of the cut)
// and limited to 64 kbit/s for 2 s; both pass every invariant, and no
// namespace or process is left.
TEST(Campaign, NetworkFaultsRunOnTheSitesHostsAsNetworkNamespaces) {
  const auto dir = fresh_dir("mao-campaign", "network");
  const auto r = run_tool_logged("mao-campaign", kCampaigns + "/standard.toml --only network-partition network-bandwidth "
                                                 "--domain 117 --domains 1 --no-plot --out " + (dir / "out").string(),
                                 dir / "campaign.log", 200);
  std::cout << r.output;
  const auto report = slurp(dir / "out" / "report.md");
  if (report.find("SKIPPED: network faults need network namespaces") != std::string::npos) {
    GTEST_SKIP() << "the network faults need root and ip(8): " << report;
  }
  EXPECT_EQ(r.exit_code, 0) << report;
  EXPECT_NE(report.find("Result: **PASS**"), std::string::npos) << report;
  const auto csv = slurp(dir / "out" / "report.csv");
  const auto header = campaign::split_csv_line(csv.substr(0, csv.find('\n')));
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    return header.size();
  };
  std::istringstream lines(csv.substr(csv.find('\n') + 1));
  int rows = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    const auto row = campaign::split_csv_line(line);
    ASSERT_LT(column("hold_measured"), row.size()) << csv;
    ++rows;
    EXPECT_EQ(row[column("status")], "run") << line;
    if (row[0] == "network-partition") {
      EXPECT_EQ(row[column("hold")], "pass") << line;
      // The controller's last command after the cut: it holds once the
      // actuator's state is older than --actuator-state-max-age, 5 T = 0.05 s
      // (issue 24 item 9; it was 1 s whatever T), to within 2 T.
      EXPECT_NEAR(std::stod(row[column("hold_measured")]), 0.05, 0.02) << line;
    }
  }
  EXPECT_EQ(rows, 2) << csv;
  // The scenario ran in the namespaces: the runner's log says so, the site's configurations exist.
  EXPECT_NE(r.output.find("on the hosts of"), std::string::npos) << r.output;
  const auto netns = run_command_logged("ip", "netns list", dir / "netns.log", 10);
  EXPECT_EQ(netns.output.find("maoc"), std::string::npos) << "a namespace of the campaign is left: " << netns.output;
  EXPECT_EQ(processes_naming((dir / "out").string()) + processes_naming(kCampaigns + "/profiles/"), 0)
      << "a process of the campaign is still running";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::testing
