// cli::number_option, cli::to_duration and parse_or_exit's --config
// messages, in-process on a CLI::App of their own (no program, no DDS).

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"

namespace mao::cli {
namespace {

struct Parsed {
  std::optional<int> code;  // parse_or_exit's: nullopt = parsed
  std::string err;
};

Parsed parse(CLI::App& app, std::vector<std::string> args) {
  args.insert(args.begin(), "prog");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const auto code = parse_or_exit(app, static_cast<int>(argv.size()), argv.data(), "prog", out, err);
  return {code, err.str()};
}

TEST(NumberOption, AcceptsTheRangeAndTheDeclaredZeroAndRefusesTheRestNamingOptionValueAndRange) {
  const struct {
    const char* value;
    bool accepted;
    const char* message;  // for a refusal
  } cases[] = {
      {"0.001", true, ""},
      {"1e7", true, ""},
      {"0", true, ""},  // declared: "until SIGINT"
      {"5", true, ""},
      {"0.0005", false, "prog: --duration: 0.0005 is out of range: allowed 0.001 .. 1e7 s, or 0 (until SIGINT)"},
      {"1e10", false, "prog: --duration: 1e10 is out of range: allowed 0.001 .. 1e7 s, or 0 (until SIGINT)"},
      {"-1", false, "--duration: -1 is out of range"},
      {"nan", false, "--duration: nan is not a finite number: allowed 0.001 .. 1e7 s"},
      {"inf", false, "--duration: inf is not a finite number"},
      {"-inf", false, "--duration: -inf is not a finite number"},
      {"1e300", false, "--duration: 1e300 is out of range"},
      {"5s", false, "--duration: 5s is not a number"},
  };
  for (const auto& c : cases) {
    CLI::App sut;
    double duration_s = -7.0;
    number_option(sut, "--duration", duration_s, "stop after this long",
                  {.min = 1e-3, .max = kMaxSeconds, .unit = "s", .zero = "until SIGINT"});
    const auto r = parse(sut, {"--duration=" + std::string(c.value)});
    if (c.accepted) {
      EXPECT_FALSE(r.code.has_value()) << c.value << ": " << r.err;
      EXPECT_EQ(duration_s, std::stod(c.value)) << c.value;
    } else {
      EXPECT_EQ(r.code, 2) << c.value;
      EXPECT_NE(r.err.find(c.message), std::string::npos) << c.value << ": " << r.err;
      EXPECT_EQ(duration_s, -7.0) << c.value << ": the target was written";
    }
  }
}

TEST(NumberOption, IntegersAreReadAsIntegersAndAMinusSignIsNotWrappedRoundOnAnUnsignedTarget) {
  const struct {
    const char* value;
    bool accepted;
  } cases[] = {{"1", true}, {"99", true}, {"0", true}, {"100", false}, {"-1", false},
               {"1.5", false}, {"1e1", false}, {"99999999999999999999", false}};
  for (const auto& c : cases) {
    CLI::App sut;
    int priority = -7;
    number_option(sut, "--realtime-priority", priority, "SCHED_FIFO priority",
                  {.min = 1, .max = 99, .zero = "normal scheduling"});
    const auto r = parse(sut, {"--realtime-priority", c.value});
    EXPECT_EQ(!r.code.has_value(), c.accepted) << c.value << ": " << r.err;
    if (!c.accepted) {
      EXPECT_NE(r.err.find("allowed an integer 1 .. 99, or 0 (normal scheduling)"), std::string::npos) << r.err;
    }
  }
  for (const char* value : {"-1", "-0", "18446744073709551615"}) {  // 2^64 - 1 is above the declared 1e12
    CLI::App sut;
    std::uint64_t every = 7;
    number_option(sut, "--drop-every", every, "every N-th", {.min = 1, .max = 1e12, .zero = "off"});
    const auto r = parse(sut, {"--drop-every", value});
    EXPECT_EQ(r.code, 2) << value << ": " << r.err;
    EXPECT_EQ(every, 7U) << value;
  }
}

TEST(NumberOption, HelpShowsTheRangeUnitAndTheMeaningOfZero) {
  CLI::App sut;
  double duration_s = 0;
  std::optional<double> interval_s;
  int domain = 0;
  number_option(sut, "--duration", duration_s, "stop after this long",
                {.min = 1e-3, .max = kMaxSeconds, .unit = "s", .zero = "until SIGINT"});
  number_option(sut, "--sample-interval", interval_s, "loop period", {.min = 1e-4, .max = 60, .unit = "s"});
  number_option(sut, "--domain", domain, "DDS domain id", {.min = 0, .max = kMaxDomainId});
  const std::string help = sut.help();
  EXPECT_NE(help.find("stop after this long [0.001 .. 1e7 s; 0: until SIGINT]"), std::string::npos) << help;
  EXPECT_NE(help.find("loop period [0.0001 .. 60 s]"), std::string::npos) << help;
  EXPECT_NE(help.find("DDS domain id [0 .. 230]"), std::string::npos) << help;
}

TEST(NumberOption, ARangeTheTargetCannotHoldOrThatIsNotFiniteIsAProgrammingError) {
  CLI::App sut;
  std::uint16_t port = 0;
  int n = 0;
  EXPECT_THROW(number_option(sut, "--port", port, "TCP port", {.min = 0, .max = 70000}), std::logic_error);
  EXPECT_THROW(number_option(sut, "--n", n, "n", {.min = 0, .max = 1e300}), std::logic_error);
  EXPECT_THROW(number_in({.min = 2, .max = 1}), std::logic_error);
}

// Seconds to integer durations: bounded before the multiplication can
// overflow. int64 nanoseconds hold 9.22e9 s; 1e10 s would be 1e19 ns.
TEST(ToDuration, RoundsToTheNearestTickAndRefusesWhatTheTickCountCannotHold) {
  using std::chrono::milliseconds;
  using std::chrono::nanoseconds;
  EXPECT_EQ(to_duration<milliseconds>(1.2346, "--timeout").count(), 1235);  // 1234.6 ms, to the nearest
  EXPECT_EQ(to_duration<nanoseconds>(kMaxSeconds, "--duration").count(), 10'000'000'000'000'000LL);
  EXPECT_EQ(to_duration<nanoseconds>(0.0, "--duration").count(), 0);
  for (double bad : {1e10, 1e300, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    try {
      (void)to_duration<nanoseconds>(bad, "--duration");
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--duration"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(to_duration<milliseconds>(1e10, "--x").count(), 10'000'000'000'000LL);  // fits in ms
}

// A --config file's bad value or key is named by file, line and key.
TEST(ConfigFile, ABadValueOrAnUnknownKeyIsNamedByFileLineAndKey) {
  const auto dir = std::filesystem::temp_directory_path() / ("mao-number-option-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "service.toml").string();
  const auto run = [&](const std::string& text, std::vector<std::string> extra = {}) {
    std::ofstream(file) << text;
    CLI::App sut;
    double heartbeat_s = 0.5;
    int min_radiators = 0;
    number_option(sut, "--heartbeat", heartbeat_s, "heartbeat", {.min = 0.01, .max = 60, .unit = "s"});
    number_option(sut, "--min-radiators", min_radiators, "radiators", {.min = 1, .max = 32});
    sut.set_config("--config");
    sut.allow_config_extras(false);
    std::vector<std::string> args{"--config", file};
    args.insert(args.end(), extra.begin(), extra.end());
    return parse(sut, args);
  };
  auto r = run("# comment\nheartbeat = 0.5\n\n  min-radiators = 0   # none\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("prog: " + file + ":4: min-radiators: 0 is out of range: allowed an integer 1 .. 32"),
            std::string::npos)
      << r.err;
  r = run("heartbeat = nan\n");
  EXPECT_NE(r.err.find(file + ":1: heartbeat: nan is not a finite number"), std::string::npos) << r.err;
  r = run("heartbeat = 0.5\nheartbeat_s = 2\n");
  EXPECT_NE(r.err.find(file + ":2: heartbeat_s: unknown key"), std::string::npos) << r.err;
  // A bad value on the command line is the command line's, though the file has the key.
  r = run("min-radiators = 3\n", {"--min-radiators", "0"});
  EXPECT_NE(r.err.find("prog: --min-radiators: 0 is out of range"), std::string::npos) << r.err;
  r = run("min-radiators = 3\nheartbeat = 2\n");
  EXPECT_FALSE(r.code.has_value()) << r.err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mao::cli
