// Every number on every mao command line is bounded by one mechanism
// (cli::number_option, common/cli/number_option.hpp), tested through the
// programs as processes:
//   - each program's (and subcommand's) --help lists every numeric option
//     with its range, "[min .. max unit; 0: meaning]" - an option of type
//     FLOAT, INT or UINT without one is a number left unchecked;
//   - from that list, each option is given NaN, inf, 1e300, -1 and 0
//     where the range does not hold them, and values just outside its
//     range: every one must exit 2 naming the option and the value;
//   - issue 24 item 6's reproductions one by one, a --config file's bad value
//     as file:line, mao-services' --for sections, and mao-sim's step bound
//     and its run.csv estimate against a full output folder.
// No DDS participant is ever created: a refused option exits before, and
// CYCLONEDDS_URI names a file that does not exist, so a program that
// accepted a bad value fails at its DDS configuration instead (exit != 2 or
// no "allowed" in its message) without sending anything.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tool_run.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

fs::path dir() {
  static const fs::path d = fresh_dir("mao-command-line-numbers", "run");
  return d;
}

// <program> <args>, with no usable DDS configuration, bounded to 20 s.
Outcome run(const std::string& program, const std::string& args) {
  const std::string no_dds = "env CYCLONEDDS_URI=file://" + (dir() / "no-such-dds.xml").string() + " ";
  return run_command_logged(no_dds + MAO_BINARY_DIR + "/bin/" + program, args, dir() / "out.log", 20);
}

// A program, or one of its subcommands, and the arguments it needs besides
// the option under test (a required --out, a positional).
struct Command {
  std::string program;
  std::string sub;   // "" or the subcommand
  std::string args;  // after the subcommand
};

std::vector<Command> commands() {
  const std::string out = (dir() / "out").string();
  const std::string rec = (dir() / "x.rec").string();
  return {
      {"mao-controller", "", ""},
      {"mao-actuator", "", ""},
      {"mao-sensor-bridge", "", ""},
      {"mao-scenario-player", "", ""},
      {"mao-homology", "", ""},
      {"maoctl", "", "status"},
      {"maoctl", "status", ""},
      {"maoctl", "enable", "controller"},
      {"maoctl", "disable", "controller"},
      {"maoctl", "recover", "controller"},
      {"maoctl", "reset", "controller"},
      {"maoctl", "dry-run", "controller on"},
      {"maoctl", "gains", "controller"},
      {"maoctl", "epl-offset", "controller"},
      {"maoctl", "confirm-offsets", "actuator"},
      {"mao-record", "", "--out '" + out + "'"},
      {"mao-monitor", "", ""},
      {"mao-spy", "", "list"},
      {"mao-spy", "list", ""},
      {"mao-spy", "echo", "mao_epl"},
      {"mao-spy", "type", "mao_epl"},
      {"mao-vdif", "record", "--listen 127.0.0.1:0 --out '" + rec + "'"},
      {"mao-vdif", "replay", "'" + rec + "' --to 127.0.0.1:5000"},
      {"mao-vdif", "emulate", "--to 127.0.0.1:5000"},
      {"mao-correlator-emulator", "", ""},
      {"mao-cosmos-emulator", "", ""},
      {"mao-sim", "", "--no-plot --out '" + out + "'"},
      {"mao-analyze", "", "--no-plot --out '" + out + "'"},
      {"mao-campaign", "", "'" + (dir() / "none.toml").string() + "'"},
      {"mao-site", "check", "x.toml"},
      {"mao-site", "generate", "x.toml --out '" + out + "'"},
  };
}

// Per-axis value lists of maoctl's commands: parsed and checked per element
// by maoctl's own command parsing (axis names and values), not one number.
bool is_value_list(const Command& c, const std::string& option) {
  return c.program == "maoctl" && ((c.sub == "gains" && (option == "--ki" || option == "--kp" || option == "--ka")) ||
                                   (c.sub == "confirm-offsets" && option == "--offsets"));
}

struct NumericOption {
  std::string name;
  bool integer = false;
  bool has_range = false;
  double min = 0, max = 0;
  bool zero_declared = false;
};

// The options of `help` (CLI11's layout: "  --name TYPE[=default]  text",
// the text on the next lines when the name is long) whose type is a number.
std::vector<NumericOption> numeric_options(const std::string& help) {
  std::vector<std::string> entries;
  std::istringstream in(help);
  for (std::string line; std::getline(in, line);) {
    const auto first = line.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    if (first <= 4 && line[first] == '-') {
      entries.push_back(line);
    } else if (first > 4 && !entries.empty()) {
      entries.back().append(" ").append(line, first, std::string::npos);
    } else {
      entries.emplace_back();  // a heading or a positional ends the entry
    }
  }
  static const std::regex option(R"(^\s+(?:-\w,)?(--[A-Za-z0-9-]+)\s+(FLOAT|INT|UINT)\b)");
  static const std::regex range(R"(\[([^\s;\]]+) \.\. ([^\s;\]]+)(?: [^;\]]+)?(; 0: [^\]]+)?\])");
  std::vector<NumericOption> found;
  for (const auto& e : entries) {
    std::smatch m;
    if (!std::regex_search(e, m, option)) continue;
    NumericOption o;
    o.name = m[1];
    o.integer = m[2] != "FLOAT";
    std::smatch r;
    for (auto it = std::sregex_iterator(e.begin(), e.end(), range); it != std::sregex_iterator(); ++it) r = *it;
    if (!r.empty()) {
      o.has_range = true;
      o.min = std::stod(r[1]);
      o.max = std::stod(r[2]);
      o.zero_declared = r[3].matched;
    }
    found.push_back(o);
  }
  return found;
}

std::string help_of(const Command& c) {
  const auto r = run(c.program, c.sub + " --help");
  EXPECT_EQ(r.exit_code, 0) << c.program << " " << c.sub << ": " << r.output;
  return r.output;
}

std::string text(double v, bool integer) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, integer ? "%.0f" : "%.6g", v);
  return buffer;
}

// Values the option must refuse, derived from its declared range.
std::vector<std::string> refused_values(const NumericOption& o) {
  std::vector<std::string> v{"nan", "inf", "1e300"};
  const auto allowed = [&](double x) { return (o.min <= x && x <= o.max) || (x == 0.0 && o.zero_declared); };
  if (!allowed(-1.0)) v.push_back("-1");
  if (!allowed(0.0)) v.push_back("0");
  const double below = o.integer ? o.min - 1 : (o.min > 0 ? o.min / 2 : o.min - std::max(1.0, std::abs(o.min)));
  if (!allowed(below)) v.push_back(text(below, o.integer));
  const double above = o.integer ? (o.max < 1e15 ? o.max + 1 : o.max * 10)
                                 : (o.max > 0 ? o.max * 2 : o.max + std::max(1.0, std::abs(o.max)));
  v.push_back(text(above, o.integer));
  if (o.integer && o.min <= 1.5 && 1.5 <= o.max) v.push_back("1.5");
  return v;
}

TEST(CommandLineNumbers, EveryNumericOptionOfEveryProgramShowsItsRangeInHelp) {
  int options = 0;
  for (const auto& c : commands()) {
    for (const auto& o : numeric_options(help_of(c))) {
      if (is_value_list(c, o.name)) continue;
      ++options;
      EXPECT_TRUE(o.has_range) << c.program << " " << c.sub << " " << o.name
                               << ": a numeric option without a declared range (cli::number_option)";
      if (o.has_range) {
        EXPECT_LE(o.min, o.max) << c.program << " " << o.name;
      }
    }
  }
  // The programs' numeric options counted by hand from their sources (grep
  // add_option / number_option in services/, tools/, common/service), so
  // that a help that lost its options cannot pass: the services 52 (each
  // has the 5 of the profile and the shell: --sample-interval, --domain,
  // --heartbeat, --realtime-priority, --max-clock-skew), maoctl 11 (--timeout
  // once per command), mao-record 2, mao-monitor 4, mao-spy 4, mao-vdif 9,
  // mao-correlator-emulator 7, mao-cosmos-emulator 17, mao-sim 1,
  // mao-analyze 4, mao-campaign 2: 113.
  EXPECT_GE(options, 113) << "fewer numeric options than the programs declare";
}

TEST(CommandLineNumbers, EveryNumericOptionRefusesNanInfinitiesHugeAndOutOfRangeValuesByName) {
  int refusals = 0;
  for (const auto& c : commands()) {
    for (const auto& o : numeric_options(help_of(c))) {
      if (is_value_list(c, o.name) || !o.has_range) continue;  // the test above reports it
      for (const auto& value : refused_values(o)) {
        const std::string args = c.sub + " " + c.args + " " + o.name + "=" + value;
        const auto r = run(c.program, args);
        ++refusals;
        EXPECT_EQ(r.exit_code, 2) << c.program << " " << args << ": " << r.output;
        EXPECT_NE(r.output.find(o.name + ": " + value + " is "), std::string::npos)
            << c.program << " " << args << ": " << r.output;
        EXPECT_NE(r.output.find("allowed"), std::string::npos) << c.program << " " << args << ": " << r.output;
      }
    }
  }
  EXPECT_GE(refusals, 113 * 5);
}

// Issue 24 item 6, one reproduction each. On main: mao-record and mao-monitor
// took --duration 1e10 (the end timer overflowed: exit 0 after 0.05 s),
// maoctl --timeout 1e300 timed out at once, the others were accepted or
// replaced silently by a default.
TEST(CommandLineNumbers, Issue24Item6ReproductionsAreRefusedByName) {
  const std::string out = (dir() / "rec").string();
  const struct {
    const char* program;
    std::string args;
    const char* message;
  } cases[] = {
      {"mao-record", "--out '" + out + "' --duration 1e10", "mao-record: --duration: 1e10 is out of range: allowed 0.001 .. 1e7 s"},
      {"mao-monitor", "--duration 1e10", "mao-monitor: --duration: 1e10 is out of range: allowed 0.001 .. 1e7 s"},
      {"maoctl", "enable controller --timeout 1e300", "maoctl: --timeout: 1e300 is out of range: allowed 0.001 .. 3600 s"},
      {"mao-homology", "--sample-interval 1e300", "--sample-interval: 1e300 is out of range: allowed 0.0001 .. 60 s"},
      {"mao-scenario-player", "--start-delay 1e300", "--start-delay: 1e300 is out of range: allowed 0 .. 86400 s"},
      {"mao-sim", "--no-plot --out '" + out + "' --dt 1e-12", "mao-sim: --dt: 1e-12 is out of range: allowed 1e-6 .. 3600 s"},
      {"mao-sensor-bridge", "--rate 0", "--rate: 0 is out of range: allowed 0.001 .. 10000 Hz"},
      {"mao-controller", "--min-radiators 0", "--min-radiators: 0 is out of range: allowed an integer 1 .. 32"},
      {"mao-controller", "--realtime-priority=-1",
       "--realtime-priority: -1 is out of range: allowed an integer 1 .. 99, or 0 (normal scheduling)"},
  };
  for (const auto& c : cases) {
    const auto r = run(c.program, c.args);
    EXPECT_EQ(r.exit_code, 2) << c.program << " " << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.program << " " << c.args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(dir() / "rec" / "run.csv"));
}

// A service's --config file: CLI11 reads it into the same options, so the
// same check; the message says where (on main: no file, no line).
TEST(CommandLineNumbers, AConfigFilesBadNumberIsNamedByFileLineAndKey) {
  const fs::path file = dir() / "controller.toml";
  std::ofstream(file) << "# mao-controller\nhomology-max-age = 5.0\nmin-radiators = 0\n";
  auto r = run("mao-controller", "--config '" + file.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-controller: " + file.string() +
                          ":3: min-radiators: 0 is out of range: allowed an integer 1 .. 32"),
            std::string::npos)
      << r.output;
  std::ofstream(file) << "sample-interval = 1e300\n";
  r = run("mao-homology", "--config '" + file.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file.string() + ":1: sample-interval: 1e300 is out of range"), std::string::npos) << r.output;
}

// mao-services gives each service its --for section: the same mechanism.
TEST(CommandLineNumbers, MaoServicesForSectionsAreCheckedByTheSameMechanism) {
  const struct {
    const char* service;
    const char* args;
    const char* message;
  } cases[] = {
      {"controller", "--min-radiators 0", "--min-radiators: 0 is out of range"},
      {"actuator", "--drive-rate 1e300", "--drive-rate: 1e300 is out of range"},
      {"sensor-bridge", "--rate 0", "--rate: 0 is out of range"},
      {"scenario-player", "--start-delay nan", "--start-delay: nan is not a finite number"},
      {"homology", "--realtime-priority=-1", "--realtime-priority: -1 is out of range"},
  };
  for (const auto& c : cases) {
    const std::string args = std::string("--run ") + c.service + " --for " + c.service + " " + c.args;
    const auto r = run("mao-services", args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << args << ": " << r.output;
  }
}

// mao-sim bounds the step count (the paper scenario is 90 s: --dt 1e-5 s
// gives 9000001 steps, above the 5000000 allowed) before it writes anything.
TEST(CommandLineNumbers, MaoSimRefusesMoreStepsThanItsBound) {
  const fs::path out = dir() / "sim-steps";
  const auto r = run("mao-sim", "--no-plot --out '" + out.string() + "' --dt 1e-5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--dt 1e-05 s: 9000001 steps over the scenario's 90 s, more than the 5000000 allowed"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out / "run.csv"));
}

// ... and refuses a run.csv it estimates will not fit the output folder: a
// 1 MiB tmpfs (a private mount namespace, as root) against the paper run at
// the profile's 1 ms: 90001 steps x 31 columns (t, 4 x 5 radiators, 5 x 2
// axes) x 21 bytes = 58590651 bytes. On main it filled the folder.
TEST(CommandLineNumbers, MaoSimRefusesARunCsvThatWillNotFitTheOutputFolder) {
  if (::geteuid() != 0 || std::system("unshare -m true > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "needs root for a private mount namespace with a small tmpfs";
  }
  const fs::path mount = dir() / "small";
  fs::create_directories(mount);
  const std::string inner = "mount -t tmpfs -o size=1m tmpfs '" + mount.string() + "' && " + MAO_BINARY_DIR +
                            "/bin/mao-sim --no-plot --out '" + (mount / "run").string() + "'; rc=\\$?; ls '" +
                            (mount / "run").string() + "'; exit \\$rc";
  const auto r = run_command_logged("unshare -m sh -c", "\"" + inner + "\"", dir() / "small.log", 60);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("mao-sim: run.csv would take about 5.86e+07 bytes (90001 steps x 31 columns x 21 bytes), but"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("1.05e+06 bytes free"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("run.csv\n"), std::string::npos) << "run.csv was written: " << r.output;
}

}  // namespace
}  // namespace mao::testing
