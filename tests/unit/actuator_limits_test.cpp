// The actuator's limits in time and the COSMOS state file, without DDS:
// CommandLimiter (node/command_limiter.hpp) on scripted
// command sequences with the clock injected, the profile's slew_limit_per_s
// key and its default, and the state file's format, refusals and atomic write.
//
// Expected values are worked out by hand in the comments; lengths in mm (the
// nobeyama45m-2024 limits: X step 0.05 .. 0.375 mm, slew 0.75 mm/s; Z step
// 0.05 .. 0.300 mm, slew 0.6 mm/s). Tolerance 1e-9 mm (sums of a few hundred
// doubles).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "config/loader.hpp"
#include "node/command_limiter.hpp"
#include "services/mao_actuator/cosmos_offsets_file.hpp"

namespace mao::services {
using node::CommandLimiter;
namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTol = 1e-9;

Eigen::VectorXd v2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

// Axes (X, Z) with the 2024 limits.
CommandLimiter limiter_2024(double step_min = 0.05, Eigen::VectorXd slew = v2(0.75, 0.6)) {
  return CommandLimiter(v2(48.0, 24.0), v2(step_min, step_min), v2(0.375, 0.300), std::move(slew));
}

// The case of issue 9: 300 commands at 100 Hz asking X 48 mm, Z -24 mm.
TEST(CommandLimiter, AFloodOfCommandsMovesNoFasterThanTheSlewLimit) {
  auto sut = limiter_2024();
  Eigen::VectorXd t;
  for (int k = 0; k < 300; ++k) t = sut.apply(v2(48.0, -24.0), 0.01);
  // X: the first command moves step_max 0.375 (the target was still "for
  // ever"); then 0.01 s adds 0.0075 mm of allowance per command, which
  // reaches step_min 0.05 after 7 commands (0.0525 mm; 6 give 0.045): 299
  // commands make floor(299 / 7) = 42 steps of 0.0525 -> 0.375 + 2.205 = 2.58.
  EXPECT_NEAR(t(0), 2.58, kTol);
  // Z: 0.300, then 9 commands per step of 0.054 (8 give 0.048 < 0.05):
  // floor(299 / 9) = 33 steps -> -(0.3 + 1.782) = -2.082.
  EXPECT_NEAR(t(1), -2.082, kTol);
  // Within step_max + slew x elapsed (2.99 s): 2.6175 and 2.094 mm.
  EXPECT_LE(t(0), 0.375 + 0.75 * 2.99 + kTol);
  EXPECT_GE(t(1), -(0.300 + 0.6 * 2.99) - kTol);
  // step_max bound the first command of each axis; the slew every later one.
  EXPECT_EQ(sut.counts().step_clamped, 2u);
  EXPECT_EQ(sut.counts().slew_clamped, 2u * 299u);
  EXPECT_EQ(sut.counts().below_step_min, 0u);
  EXPECT_EQ(sut.counts().travel_clamped, 0u);
}

TEST(CommandLimiter, WithoutStepMinTheFloodFollowsTheSlewExactly) {
  auto sut = limiter_2024(0.0);
  Eigen::VectorXd t;
  for (int k = 0; k < 300; ++k) t = sut.apply(v2(48.0, -24.0), 0.01);
  // 0.375 + 299 x 0.0075 = 2.6175 = step_max + slew x 2.99 s; Z 0.3 + 299 x 0.006 = 2.094.
  EXPECT_NEAR(t(0), 2.6175, kTol);
  EXPECT_NEAR(t(1), -2.094, kTol);
}

TEST(CommandLimiter, AnInfiniteSlewLimitIsThePerCommandLimitAlone) {
  // What was seen before the slew limit: 128 commands of 0.375 mm reach 48 mm.
  auto sut = limiter_2024(0.05, v2(kInf, kInf));
  Eigen::VectorXd t;
  for (int k = 0; k < 128; ++k) t = sut.apply(v2(48.0, -24.0), 0.01);
  EXPECT_NEAR(t(0), 48.0, kTol);  // 128 x 0.375
  EXPECT_NEAR(t(1), -24.0, kTol);  // 80 x 0.3, then at the travel limit
  EXPECT_EQ(sut.counts().slew_clamped, 0u);
}

TEST(CommandLimiter, OneCommandAfterALongPauseIsStillBoundedByStepMax) {
  auto sut = limiter_2024();
  sut.apply(v2(0.375, 0.0), 0.0);  // first: 0.375 (allowance unbounded, step_max 0.375)
  // 100 s later: slew allows 75 mm, step_max 0.375 binds: 0.75.
  const Eigen::VectorXd t = sut.apply(v2(10.0, 0.0), 100.0);
  EXPECT_NEAR(t(0), 0.75, kTol);
  EXPECT_EQ(sut.counts().step_clamped, 1u);
  EXPECT_EQ(sut.counts().slew_clamped, 0u);
}

TEST(CommandLimiter, AShortPauseAllowsSlewTimesThePause) {
  auto sut = limiter_2024();
  sut.apply(v2(0.3, 0.0), 0.0);  // X 0.3
  // 0.2 s later: 0.75 x 0.2 = 0.15 mm < step_max: 0.45.
  EXPECT_NEAR(sut.apply(v2(1.0, 0.0), 0.2)(0), 0.45, kTol);
  EXPECT_EQ(sut.counts().slew_clamped, 1u);
  // A request within the allowance is made exactly: 0.1 s more, 0.075 allowed, 0.07 asked.
  EXPECT_NEAR(sut.apply(v2(0.52, 0.0), 0.1)(0), 0.52, kTol);
  EXPECT_EQ(sut.counts().slew_clamped, 1u);
}

TEST(CommandLimiter, EachAxisCountsItsOwnTimeSinceItLastMoved) {
  auto sut = limiter_2024();
  sut.apply(v2(0.1, 0.1), 0.0);  // both move
  // 0.05 s later: X allowance 0.0375 < step_min: waits; Z 0.03 asked: below step_min.
  Eigen::VectorXd t = sut.apply(v2(1.0, 0.13), 0.05);
  EXPECT_NEAR(t(0), 0.1, kTol);
  EXPECT_NEAR(t(1), 0.1, kTol);
  EXPECT_EQ(sut.counts().slew_clamped, 1u);
  EXPECT_EQ(sut.counts().below_step_min, 1u);
  // 0.05 s more: X 0.1 s -> 0.075 allowed: 0.175; Z 0.1 s -> 0.06, 0.06 asked: made.
  t = sut.apply(v2(1.0, 0.16), 0.05);
  EXPECT_NEAR(t(0), 0.175, kTol);
  EXPECT_NEAR(t(1), 0.16, kTol);
  // 0.05 s more: X moved just now (0.0375 allowed, waits); Z moved too.
  t = sut.apply(v2(1.0, 0.5), 0.05);
  EXPECT_NEAR(t(0), 0.175, kTol);
  EXPECT_NEAR(t(1), 0.16, kTol);
}

TEST(CommandLimiter, ABadClockGivesNoAllowance) {
  auto sut = limiter_2024();
  sut.apply(v2(0.3, 0.0), 0.0);
  // NaN or negative elapsed count as 0: nothing more is allowed.
  EXPECT_NEAR(sut.apply(v2(1.0, 0.0), std::nan(""))(0), 0.3, kTol);
  EXPECT_NEAR(sut.apply(v2(1.0, 0.0), -5.0)(0), 0.3, kTol);
  // Then 0.1 s: 0.075.
  EXPECT_NEAR(sut.apply(v2(1.0, 0.0), 0.1)(0), 0.375, kTol);
}

TEST(CommandLimiter, RebaseMovesThePreviousTargetNotTheAllowance) {
  auto sut = limiter_2024();
  sut.apply(v2(0.3, 0.0), 0.0);
  sut.rebase(v2(12.75, -10.2));  // e.g. the offsets COSMOS confirmed
  // 1 s later: from 12.75 by at most step_max (slew allows 0.75).
  const Eigen::VectorXd t = sut.apply(v2(0.375, -0.3), 1.0);
  EXPECT_NEAR(t(0), 12.375, kTol);
  EXPECT_NEAR(t(1), -9.9, kTol);
}

TEST(CommandLimiter, RefusesMismatchedSizesAndANonPositiveSlew) {
  EXPECT_THROW(CommandLimiter(v2(1, 1), v2(0, 0), v2(1, 1), Eigen::VectorXd::Ones(1)), std::invalid_argument);
  try {
    CommandLimiter(v2(1, 1), v2(0, 0), v2(1, 1), v2(1.0, 0.0));
    ADD_FAILURE() << "accepted a zero slew limit";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("axis 1 slew limit 0"), std::string::npos) << e.what();
  }
}

// ---- the profile key ----

std::string profile_2024_text() {
  std::ifstream in(std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-2024.toml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string without(std::string text, const std::string& line) {
  const auto at = text.find(line);
  EXPECT_NE(at, std::string::npos) << line;
  if (at != std::string::npos) text.erase(at, line.size());
  return text;
}

TEST(ProfileSlewLimit, ShippedProfilesAndTheDefault) {
  const auto p = config::load_profile("nobeyama45m-2024");  // axes Z, X
  EXPECT_DOUBLE_EQ(p.slew_limit_per_s(0), 0.6);
  EXPECT_DOUBLE_EQ(p.slew_limit_per_s(1), 0.75);
  // Absent: step_max / sample_interval_s = 0.300 / 0.5 and 0.375 / 0.5, the same.
  std::string t = without(profile_2024_text(), "slew_limit_per_s = 0.600\n");
  t = without(t, "slew_limit_per_s = 0.750      # mm/s: step_max per the group's 0.5 s period (see Z)\n");
  const auto d = config::parse_profile(t, "no-slew.toml");
  EXPECT_DOUBLE_EQ(d.slew_limit_per_s(0), 0.6);
  EXPECT_DOUBLE_EQ(d.slew_limit_per_s(1), 0.75);
  // inf: no slew limit, as for travel_limit and step_max.
  std::string inf = profile_2024_text();
  inf.replace(inf.find("slew_limit_per_s = 0.600"), 24, "slew_limit_per_s = inf");
  EXPECT_TRUE(std::isinf(config::parse_profile(inf, "inf.toml").slew_limit_per_s(0)));
  // The paper's drive has no step_max: no slew limit either.
  const auto paper = config::load_profile("nobeyama45m-paper");
  EXPECT_TRUE(std::isinf(paper.slew_limit_per_s(0)));
  EXPECT_TRUE(std::isinf(paper.slew_limit_per_s(1)));
}

TEST(ProfileSlewLimit, ANonPositiveOrNotANumberSlewIsRefusedNamingTheKey) {
  for (const auto& [value, why] : {std::pair<std::string, std::string>{"0.0", "must be > 0"},
                                   {"-0.5", "must be > 0"},
                                   {"nan", "slew_limit_per_s"},
                                   {"1e10", "within +-1e9"}}) {
    std::string t = profile_2024_text();
    t.replace(t.find("slew_limit_per_s = 0.600"), 24, "slew_limit_per_s = " + value);
    try {
      config::parse_profile(t, "bad.toml");
      ADD_FAILURE() << "accepted slew_limit_per_s = " << value;
    } catch (const config::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("bad.toml"), std::string::npos) << m;
      EXPECT_NE(m.find("slew_limit_per_s"), std::string::npos) << m;
      EXPECT_NE(m.find(why), std::string::npos) << value << ": " << m;
    }
  }
}

// ---- the state file ----

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(MAO_BINARY_DIR) / "test-logs" / "actuator_limits" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(CosmosStateFile, WrittenAtomicallyAndReadBack) {
  const fs::path dir = temp_dir("write");
  const std::string path = (dir / "nobeyama45m-cosmos-offsets").string();
  EXPECT_EQ(write_cosmos_offsets(path, "nobeyama45m", {12.75, -10.2}), "");
  EXPECT_FALSE(fs::exists(path + ".tmp"));  // renamed
  const auto r = read_cosmos_offsets(path, "nobeyama45m");
  ASSERT_TRUE(r.offsets.has_value()) << r.problem;
  EXPECT_DOUBLE_EQ(r.offsets->x_mm, 12.75);
  EXPECT_DOUBLE_EQ(r.offsets->z_mm, -10.2);
  // The wire's 4 decimals in the text.
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("\nx_mm = 12.7500\nz_mm = -10.2000\n"), std::string::npos) << text.str();
  // Overwritten in place.
  EXPECT_EQ(write_cosmos_offsets(path, "nobeyama45m", {12.375, -9.9}), "");
  EXPECT_DOUBLE_EQ(read_cosmos_offsets(path, "nobeyama45m").offsets->x_mm, 12.375);
  // A directory that does not exist: the error names the file, nothing is created.
  const std::string nowhere = (dir / "missing" / "offsets").string();
  const std::string why = write_cosmos_offsets(nowhere, "nobeyama45m", {0.0, 0.0});
  EXPECT_NE(why.find(nowhere + ".tmp"), std::string::npos) << why;
  EXPECT_NE(why.find("No such file"), std::string::npos) << why;
}

TEST(CosmosStateFile, MissingUnreadableAndCorruptFilesAreRefusedNamingTheFileAndWhy) {
  const fs::path dir = temp_dir("refuse");
  const std::string path = (dir / "offsets").string();
  auto r = read_cosmos_offsets(path, "nobeyama45m");
  EXPECT_FALSE(r.offsets.has_value());
  EXPECT_TRUE(r.missing);
  EXPECT_EQ(r.problem, "no state file " + path);

  r = read_cosmos_offsets(dir.string(), "nobeyama45m");  // a directory
  EXPECT_FALSE(r.offsets.has_value());
  EXPECT_FALSE(r.missing);
  EXPECT_EQ(r.problem, "state file " + dir.string() + ": not a regular file");

  struct Case {
    const char* text;
    const char* why;
  };
  const Case cases[] = {
      {"", "missing key telescope"},
      {"telescope = nobeyama45m\nx_mm = 1\n", "missing key z_mm"},
      {"telescope = nobeyama45m\nx_mm = 1\nz_mm = 2\nx_mm = 3\n", "line 4: key x_mm repeated (first on line 2)"},
      {"telescope = nobeyama45m\nx_mm = 12.7.5\nz_mm = 0\n", "line 2: x_mm \"12.7.5\" is not a finite number"},
      {"telescope = nobeyama45m\nx_mm = nan\nz_mm = 0\n", "line 2: x_mm \"nan\" is not a finite number"},
      {"telescope = nobeyama45m\nx_mm = 1\nz_mm =\n", "line 3: z_mm \"\" is not a finite number"},
      {"telescope = other\nx_mm = 1\nz_mm = 2\n", "line 1: telescope \"other\", this actuator's is \"nobeyama45m\""},
      {"telescope = nobeyama45m\ny_mm = 1\n", "line 2: unknown key \"y_mm\""},
      {"\x01\x02garbage\n", "line 1: expected key = value"},
  };
  for (const Case& c : cases) {
    std::ofstream(path, std::ios::trunc) << c.text;
    r = read_cosmos_offsets(path, "nobeyama45m");
    EXPECT_FALSE(r.offsets.has_value()) << c.text;
    EXPECT_FALSE(r.missing);
    EXPECT_EQ(r.problem.rfind("state file " + path + " is corrupt: ", 0), 0u) << r.problem;
    EXPECT_NE(r.problem.find(c.why), std::string::npos) << r.problem;
  }
}

}  // namespace
}  // namespace mao::services
