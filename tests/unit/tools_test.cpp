// The command-line tools end to end: mao-sim in-process (outputs and
// summary) and as a process (exit codes and messages for bad input), and
// mao-analyze as a process.

#include <gtest/gtest.h>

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

TEST(MaoSim, BadArgumentsExitNonZero) {
  const fs::path dir = fresh_dir("args");
  auto r = run_tool("mao-sim", "--dt -1 --no-plot --out '" + (dir / "o").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("simulation step -1 s: must be finite and > 0"), std::string::npos) << r.output;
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
  EXPECT_NE(r.output.find("mao-controller: --config: unknown key 'homology_maximum'"), std::string::npos) << r.output;
  r = run_tool("mao-controller", "--no-such-option", dir);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-controller: The following argument was not expected: --no-such-option"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mao::tools
