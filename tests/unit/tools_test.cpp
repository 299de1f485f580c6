// The command-line tools end to end: mao-sim in-process (outputs and
// summary) and as a process (exit codes and messages for bad input), and
// mao-analyze as a process.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "report/csv_writer.hpp"
#include "sim_tool.hpp"
#include "tool_run.hpp"

namespace mao::tools {
namespace {

namespace fs = std::filesystem;

using testing::Outcome;
using testing::run_tool;
using testing::slurp;
fs::path fresh_dir(const std::string& name) { return testing::fresh_dir("mao-tools-test", name); }

TEST(MaoSim, PaperRunWritesCsvFigureAndSummary) {
  const fs::path dir = fresh_dir("paper");
  const std::string out_arg = (dir / "run").string();
  const char* argv[] = {"mao-sim", "--profile", "nobeyama45m-paper", "--scenario", "paper",
                        "--out", out_arg.c_str()};
  std::ostringstream out, err;
  ASSERT_EQ(run_mao_sim(7, argv, out, err), 0) << err.str();
  // CSV: the header, then one row per step (90 s / 1 ms + 1).
  std::ifstream csv(dir / "run" / "run.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "t,w1,w2,w3,w4,w5,y1,y2,y3,y4,y5,g1,g2,g3,g4,g5,q1,q2,q3,q4,q5,xi1,xi2,v1,v2,"
            "ut1,ut2,u1,u2,p1,p2");
  std::size_t rows = 0;
  std::string line, last;
  while (std::getline(csv, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 90001U);
  EXPECT_EQ(last.substr(0, 3), "90,");
  // PNG: the file starts with the PNG signature.
  const std::string png = slurp(dir / "run" / "run.png");
  ASSERT_GT(png.size(), 8U);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // Summary: segment by segment.
  const std::string s = out.str();
  EXPECT_NE(s.find("segment [10, 20) s: 10 w1"), std::string::npos) << s;
  const auto seg50 = s.find("segment [50, 60) s: 20 w1");
  ASSERT_NE(seg50, std::string::npos) << s;
  EXPECT_NE(s.find("saturated: u_Z at -4", seg50), std::string::npos);
  EXPECT_NE(s.find("xi_hat: settled at a non-zero constant", seg50), std::string::npos);
  const auto seg10 = s.find("segment [10, 20)");
  EXPECT_LT(s.find("xi_hat: converged to 0", seg10), seg50);
  fs::remove_all(dir);
}

// A disturbance that lasts to the end of the run (end_s = duration_s): its
// segment is judged on the samples while it acts, not on the run's final
// sample at duration_s, when it has ended (w = 0 there). 10 w1 on paper-fast
// is unsaturated (u = -M+ 10 w1 = [-2.526, -0.613], numpy) and settles in
// 3 s (slowest pole -7.85/s: e^-23), so xi_hat converges to 0.
TEST(MaoSim, ASegmentEndingAtTheRunsEndIsJudgedWhileItsDisturbanceActs) {
  const fs::path dir = fresh_dir("segment-end");
  const fs::path scenario = dir / "const-w1.toml";
  std::ofstream(scenario) << "name = \"const-w1\"\nlength_unit = \"arbitrary\"\nduration_s = 4.0\nradiator_count = 5\n"
                             "[directions]\nw1 = [0.435, 0.302, 0.302, 0.376, 0.698]\n"
                             "[[disturbance]]\nkind = \"constant\"\nstart_s = 1.0\nend_s = 4.0\ndirection = \"w1\"\n"
                             "amplitude = 10.0\n[elevation]\nconstant_deg = 45.0\n";
  const std::string scenario_arg = scenario.string(), out_arg = (dir / "run").string();
  const char* argv[] = {"mao-sim", "--profile", "nobeyama45m-paper-fast", "--scenario", scenario_arg.c_str(),
                        "--no-plot", "--out", out_arg.c_str()};
  std::ostringstream out, err;
  ASSERT_EQ(run_mao_sim(8, argv, out, err), 0) << err.str();
  const std::string s = out.str();
  const auto segment = s.find("segment [1, 4) s: 10 w1");
  ASSERT_NE(segment, std::string::npos) << s;
  EXPECT_NE(s.find("xi_hat: converged to 0", segment), std::string::npos) << s;
  EXPECT_EQ(s.find("NOT settled"), std::string::npos) << s;
  // Its values are those of its last sample before 4 s (the run's step is the profile's).
  const auto at = s.find("at t = ", segment);
  ASSERT_NE(at, std::string::npos) << s;
  EXPECT_LT(std::stod(s.substr(at + 7)), 4.0) << s;
  fs::remove_all(dir);
}

TEST(MaoSim, CsvRowsReadBackToTheSimulatedNumbers) {
  const fs::path dir = fresh_dir("csv");
  const std::string out_arg = (dir / "run").string();
  const char* argv[] = {"mao-sim", "--scenario", "steps-ramps-sines", "--dt", "0.01", "--no-plot",
                        "--out", out_arg.c_str()};
  std::ostringstream out, err;
  ASSERT_EQ(run_mao_sim(8, argv, out, err), 0) << err.str();
  std::ifstream csv(dir / "run" / "run.csv");
  std::string line;
  std::getline(csv, line);
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::stringstream fields(line);
    std::string field;
    int count = 0;
    while (std::getline(fields, field, ',')) {
      ++count;
      EXPECT_NO_THROW((void)std::stod(field)) << field;
    }
    ASSERT_EQ(count, 31) << line;
  }
  EXPECT_EQ(rows, 12001U);  // 120 s / 10 ms + 1
  EXPECT_FALSE(fs::exists(dir / "run" / "run.png"));
  EXPECT_TRUE(fs::exists(dir / "run" / "run.gp"));
  fs::remove_all(dir);
}

TEST(MaoSim, BadProfileFileExitsNonZeroNamingFileKeyAndValue) {
  const fs::path dir = fresh_dir("bad");
  std::string text = slurp(std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-paper.toml");
  const std::string from = "proportional_gain = 0.316";
  text.replace(text.find(from), from.size(), "proportional_gain = -0.316");
  const fs::path bad = dir / "bad-profile.toml";
  std::ofstream(bad) << text;
  const auto r = run_tool("mao-sim", "--profile '" + bad.string() + "' --out '" + (dir / "o").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("axis[0].proportional_gain = -0.316: must be >= 0"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "o"));  // nothing written for a refused configuration
  fs::remove_all(dir);
}

// Issue 9, as seen: amplitude = inf or 1e308 ran (exit 0, the inf segment
// "converged to 0"); a directory as the profile said "name: missing required key".
TEST(MaoSim, InfiniteOrHugeAmplitudeAndADirectoryAsProfileExitTwoNamingThem) {
  const fs::path dir = fresh_dir("inf");
  const std::string paper = slurp(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/paper.toml");
  const std::string from = "amplitude = 10.0";
  // Line and column of the first amplitude's value, counted here.
  const auto at = paper.find(from);
  const auto line = 1 + std::count(paper.begin(), paper.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  const auto column = at - paper.rfind('\n', at) + std::string("amplitude = ").size();
  for (const auto& [value, reason] : {std::pair<std::string, std::string>{"inf", "inf: must be finite"},
                                      {"1e308", "1e+308: must be within +-1e9"}}) {
    std::string text = paper;
    text.replace(at, from.size(), "amplitude = " + value);
    const fs::path bad = dir / ("amplitude-" + value + ".toml");
    std::ofstream(bad) << text;
    const auto r = run_tool("mao-sim", "--scenario '" + bad.string() + "' --no-plot --out '" + (dir / "o").string() + "'",
                            dir);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(bad.string() + ":" + std::to_string(line) + ":" + std::to_string(column) +
                            ": disturbance[0].amplitude = " + reason),
              std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("converged"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "o"));
  }
  const std::string profiles = std::string(MAO_SOURCE_DIR) + "/deploy/profiles";
  const auto r = run_tool("mao-sim", "--profile '" + profiles + "' --no-plot --out '" + (dir / "o").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(profiles + ": is a directory, not a profile file"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("missing required key"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(MaoSim, BadArgumentsExitNonZero) {
  const fs::path dir = fresh_dir("args");
  auto r = run_tool("mao-sim", "--dt -1 --no-plot --out '" + (dir / "o").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-sim: --dt: -1 is out of range: allowed 1e-6 .. 3600 s"), std::string::npos) << r.output;
  r = run_tool("mao-sim", "--scenario wind-2024", dir);  // mm scenario on the arbitrary-unit profile
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot be converted"), std::string::npos) << r.output;
  r = run_tool("mao-sim", "--no-such-flag", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove_all(dir);
}

TEST(MaoAnalyze, ReportsTheGroupsPeriodAndWritesTheSensitivity) {
  const fs::path dir = fresh_dir("analyze");
  const auto r = run_tool("mao-analyze", "--profile nobeyama45m-2024 --dt 0.5 --out '" + dir.string() +
                                             "' --disturbance 0.434,0.224,0.224,0.597,0.597",
                          dir);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // Forward Euler (the group's tool) diverges in saturation at 0.5 s.
  EXPECT_NE(r.output.find("warning: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1.48"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "sensitivity.csv"));
  EXPECT_EQ(slurp(dir / "sensitivity.png").substr(1, 3), "PNG");
  const auto bad = run_tool("mao-analyze", "--disturbance 1,2,3 --out '" + dir.string() + "'", dir);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::tools

namespace mao::tools {
namespace {

TEST(ServiceOptions, AnUnknownKeyInTheConfigFileIsNamedAndNothingStarts) {
  // Parsing fails before any DDS participant exists, so no DDS traffic.
  const fs::path dir = fresh_dir("service-config");
  std::ofstream(dir / "controller.toml") << "homology-max-age = 2.0\nhomology_maximum = 3\n";
  auto r = run_tool("mao-controller", "--config '" + (dir / "controller.toml").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-controller: " + (dir / "controller.toml").string() + ":2: homology_maximum: unknown key"),
            std::string::npos)
      << r.output;
  r = run_tool("mao-controller", "--no-such-option", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-controller: The following argument was not expected: --no-such-option"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

// Each service checks its settings before it joins the DDS domain: with a DDS
// configuration that cannot even be read, a bad setting is still what is
// reported (exit 2), and Cyclone is never asked for a participant.
TEST(ServiceSettings, ABadSettingIsRefusedBeforeTheServiceJoinsTheDdsDomain) {
  const fs::path dir = fresh_dir("service-settings");
  const std::string no_dds = "env CYCLONEDDS_URI=file://" + (dir / "no-such-dds.xml").string() + " ";
  const auto run = [&](const std::string& service, const std::string& args) {
    return testing::run_command_logged(no_dds + MAO_BINARY_DIR + "/bin/" + service, "--domain 79 " + args,
                                       dir / (service + ".log"), 30);
  };
  const struct {
    const char* service;
    const char* args;
    const char* message;
  } cases[] = {
      {"mao-controller", "--epl-deadline -1", "--epl-deadline: -1 is out of range: allowed 0.0001 .. 3600 s"},
      {"mao-actuator", "--drive-rate 100 --state-rate 500", "--state-rate 500.000000: must not exceed --drive-rate 100"},
      {"mao-actuator", "--backend cosmos", "--backend cosmos: profile nobeyama45m-paper has length_unit \"arbitrary\""},
      {"mao-sensor-bridge", "--rate -5", "--rate: -5 is out of range: allowed 0.001 .. 10000 Hz"},
      {"mao-sensor-bridge", "--profile nobeyama45m-paper-mm --source correlator --bin-channels 0",
       "--bin-channels: 0 is out of range: allowed an integer 1 .. 8192"},
      {"mao-sensor-bridge", "--profile nobeyama45m-paper-mm --source correlator --epl-period 0.5",
       "--epl-period 0.5: longer than 1.25 T"},
      {"mao-scenario-player", "--lead-in -1", "--lead-in: -1 is out of range: allowed 0 .. 3600 s"},
  };
  for (const auto& c : cases) {
    const auto r = run(c.service, c.args);
    EXPECT_EQ(r.exit_code, 2) << c.service << " " << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.service << " " << c.args << ": " << r.output;
    EXPECT_EQ(r.output.find("participant"), std::string::npos) << c.service << " " << c.args << ": " << r.output;
    EXPECT_EQ(r.output.find("configuration file"), std::string::npos) << c.service << " " << c.args << ": " << r.output;
  }
  // The control: good settings do reach DDS, which refuses the unreadable configuration.
  const auto r = run("mao-controller", "");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // The domain is created from CYCLONEDDS_URI before any participant; mao's
  // message names the configuration it was given.
  const auto at = r.output.find("creating DDS domain");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no-such-dds.xml", at), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// deploy/platform-jitter.sh counts a cyclictest histogram (bucket in us, then
// one count per thread) against the slack 0.5 T. Hand-made histogram, counts
// summed by hand:
//   thread 0: 900 + 50 + 30 + 10 + 7 + 2 = 999 in the histogram, 1 overflow;
//     at 1 kHz (slack 500 us): >= 500 us 30 + 10 + 7 + 2 + 1 = 50, >= 1000 us 7 + 2 + 1 = 10;
//     at 100 Hz (slack 5 ms): only the overflow (> the 10 ms histogram), 1.
//   thread 1: 950 + 40 + 5 + 3 + 1 = 999, no overflow;
//     at 1 kHz: >= 500 us 5 + 3 + 1 = 9, >= 1000 us 1; at 100 Hz: 0.
std::string platform_jitter(const std::string& args, const fs::path& dir, int& exit_code) {
  const auto r = testing::run_command_logged("bash " + std::string(MAO_SOURCE_DIR) + "/deploy/platform-jitter.sh",
                                             args, dir / "platform-jitter.log", 30);
  exit_code = r.exit_code;
  return r.output;
}

TEST(PlatformJitter, CountsTheWakeUpsLaterThanHalfAPeriodInACyclictestHistogram) {
  const fs::path dir = fresh_dir("jitter");
  const fs::path log = dir / "cyclictest.log";
  std::ofstream(log) << "# /dev/cpu_dma_latency set to 0us\n# Histogram\n"
                        "000010 000900\t000950\n000499 000050\t000040\n000500 000030\t000005\n"
                        "000999 000010\t000003\n001000 000007\t000001\n001500 000002\t000000\n"
                        "# Total: 000000999 000000999\n# Min Latencies: 00010 00010\n"
                        "# Avg Latencies: 00020 00020\n# Max Latencies: 12000 01500\n"
                        "# Histogram Overflows: 00001 00000\n";
  int rc = 0;
  std::string out = platform_jitter("--from '" + log.string() + "' 1000", dir, rc);
  EXPECT_EQ(rc, 1) << out;  // some wake-ups late: the host cannot hold the deadline
  EXPECT_NE(out.find("thread 0: 1000 wake-ups, 50 late by >= 500 us (0.5 T: a deadline miss), 10 by >= 1000 us (T), "
                     "max 12.000 ms"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("thread 1: 999 wake-ups, 9 late by >= 500 us (0.5 T: a deadline miss), 1 by >= 1000 us (T), "
                     "max 1.500 ms"),
            std::string::npos)
      << out;
  out = platform_jitter("--from '" + log.string() + "' 100", dir, rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("thread 0: 1000 wake-ups, 1 late by >= 5000 us"), std::string::npos) << out;
  EXPECT_NE(out.find("thread 1: 999 wake-ups, 0 late by >= 5000 us"), std::string::npos) << out;

  // Without the overflow nothing is 5 ms late: the host holds a 100 Hz loop's deadline.
  std::string text = slurp(log);
  text.replace(text.find("Overflows: 00001"), 16, "Overflows: 00000");
  std::ofstream(log) << text;
  out = platform_jitter("--from '" + log.string() + "' 100", dir, rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("thread 0: 999 wake-ups, 0 late by >= 5000 us"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(PlatformJitter, BadArgumentsAreNamedAndNothingRuns) {
  const fs::path dir = fresh_dir("jitter-args");
  int rc = 0;
  std::string out = platform_jitter("0 60", dir, rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("RATE_HZ '0': a whole number of Hz, 1..100000"), std::string::npos) << out;
  out = platform_jitter("1000 soon", dir, rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("SECONDS 'soon': a whole number of seconds, at least 1"), std::string::npos) << out;
  out = platform_jitter("1000 60 'cpu1'", dir, rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("CPU LIST 'cpu1': CPU numbers and ranges"), std::string::npos) << out;
  out = platform_jitter("1000 60 1 100", dir, rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("RT PRIORITY '100': 0 (SCHED_OTHER) or 1..99 (SCHED_FIFO)"), std::string::npos) << out;
  out = platform_jitter("--from '" + (dir / "missing.log").string() + "' 1000", dir, rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("no such readable file"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::tools
