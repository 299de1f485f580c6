// Tests of the configuration layer: the shipped profiles and scenarios load
// with the numbers of their sources, and every kind of bad configuration is
// refused with a message naming the file, the key and the value.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "config/loader.hpp"

namespace mao::config {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string paper_profile_text() {
  return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-paper.toml");
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test setup: '" << from << "' not in the profile";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Parses `text` as a profile and returns the error message ("" if none).
std::string profile_error(const std::string& text) {
  try {
    parse_profile(text, "bad.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void expect_contains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "message: " << message << "\nwanted: " << part;
}

TEST(Profiles, PaperProfileHasThePapersNumbers) {
  const auto sut = load_profile("nobeyama45m-paper");
  EXPECT_EQ(sut.source, "embedded:nobeyama45m-paper");
  ASSERT_EQ(sut.radiator_count(), 5);
  ASSERT_EQ(sut.axis_count(), 2);
  EXPECT_EQ(sut.axis_names[0], "Z");
  EXPECT_DOUBLE_EQ(sut.measurement_matrix(0, 0), 1.960);
  EXPECT_DOUBLE_EQ(sut.measurement_matrix(3, 1), 0.731);
  EXPECT_DOUBLE_EQ(sut.time_constant_s(1), 0.2);
  EXPECT_DOUBLE_EQ(sut.gains.integral(0), 1.57);
  EXPECT_DOUBLE_EQ(sut.gains.proportional(1), 0.316);
  EXPECT_NEAR(sut.gains.anti_windup(0), 1.0 / 0.316, 1e-15);
  EXPECT_DOUBLE_EQ(sut.saturation_limit(0), 4.0);
  EXPECT_STREQ(sut.homology->kind(), "zero");
  EXPECT_EQ(sut.discretisation, control::Discretisation::kExactZoh);
}

TEST(Profiles, Profile2024HasTheFeedModelAndTelescopeLimits) {
  const auto sut = load_profile("nobeyama45m-2024");
  EXPECT_EQ(sut.length_unit, "mm");
  EXPECT_EQ(sut.radiator_names[3], "b");
  EXPECT_DOUBLE_EQ(sut.measurement_matrix(3, 0), 1.587);  // feed b EPL/dZ
  EXPECT_DOUBLE_EQ(sut.measurement_matrix(3, 1), 0.7360);  // feed b EPL/dX
  EXPECT_DOUBLE_EQ(sut.travel_limit(0), 24.0);
  EXPECT_DOUBLE_EQ(sut.travel_limit(1), 48.0);
  EXPECT_DOUBLE_EQ(sut.saturation_limit(1), 38.0);
  EXPECT_DOUBLE_EQ(sut.step_max(0), 0.300);
  EXPECT_DOUBLE_EQ(sut.sample_interval_s, 0.5);
  // Feed t at el = 90 deg: 95.264 sin(22.31 deg) + 28.751 mm
  // = 95.264 * 0.379618 + 28.751 = 64.9149 mm (sine to six digits).
  Eigen::VectorXd g(5);
  sut.homology->evaluate(control::deg_to_rad(90.0), g);
  EXPECT_NEAR(g(1), 95.264 * 0.379618 + 28.751, 1e-4);
}

TEST(Profiles, LoadsFromAPathAndNamesItInErrors) {
  const std::string path = std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-2024.toml";
  EXPECT_EQ(load_profile(path).source, path);
  try {
    load_profile("/nonexistent/x.toml");
    FAIL();
  } catch (const ConfigError& e) {
    expect_contains(e.what(), "/nonexistent/x.toml: cannot open profile file");
  }
  try {
    load_profile("no-such-profile");
    FAIL();
  } catch (const ConfigError& e) {
    expect_contains(e.what(), "known: nobeyama45m-paper, nobeyama45m-2024");
  }
}

TEST(ProfileErrors, WrongShapeOfAMeasurementRow) {
  const auto message = profile_error(
      replaced(paper_profile_text(), "measurement_row = [1.607, -0.731]", "measurement_row = [1.607, -0.731, 2.0]"));
  expect_contains(message, "bad.toml:");
  expect_contains(message, "radiator[1].measurement_row = [1.607, -0.731, 2]: has 3 entries, expected 2");
}

TEST(ProfileErrors, RankDeficientMeasurementMatrix) {
  std::string text = paper_profile_text();
  // Make the X column a multiple of the Z column: rank 1.
  text = replaced(text, "[1.960, -0.259]", "[1.960, 3.920]");
  text = replaced(text, "[1.607, -0.731]", "[1.607, 3.214]");
  text = replaced(text, "[1.607, 0.0]", "[1.607, 3.214]");
  text = replaced(text, "[1.607, 0.731]", "[1.607, 3.214]");
  text = replaced(text, "[1.607, 0.0]", "[1.607, 3.214]");
  const auto message = profile_error(text);
  expect_contains(message, "bad.toml: radiator[*].measurement_row");
  expect_contains(message, "does not have full column rank: numerical rank 1 < 2");
}

TEST(ProfileErrors, NegativeGain) {
  const auto message = profile_error(
      replaced(paper_profile_text(), "integral_gain_per_s = 1.57", "integral_gain_per_s = -1.57"));
  expect_contains(message, "axis[0].integral_gain_per_s = -1.57: must be > 0");
}

TEST(ProfileErrors, NanGain) {
  std::string text = paper_profile_text();
  const auto second_axis = text.find("name = \"X\"");
  const auto at = text.find("proportional_gain = 0.316", second_axis);
  text.replace(at, std::string("proportional_gain = 0.316").size(), "proportional_gain = nan");
  const auto message = profile_error(text);
  expect_contains(message, "axis[1].proportional_gain = nan: must be a number, not NaN");
}

TEST(ProfileErrors, UnknownKey) {
  const auto message = profile_error(
      replaced(paper_profile_text(), "proportional_gain = 0.316", "proportional_gain = 0.316\nintegral_time_s = 0.2"));
  expect_contains(message, "axis[0].integral_time_s = 0.2: unknown key (known here: ");
}

TEST(ProfileErrors, MisspeltKeyIsReportedAsMissingWithTheStranger) {
  const auto message = profile_error(
      replaced(paper_profile_text(), "proportional_gain = 0.316", "proportional_gian = 0.316"));
  expect_contains(message, "axis[0].proportional_gain: missing required key (is 'proportional_gian' a misspelling of it?)");
}

TEST(ProfileErrors, MissingKey) {
  const auto message = profile_error(
      replaced(paper_profile_text(), "time_constant_s = 0.2", "# removed"));
  expect_contains(message, "axis[0].time_constant_s: missing required key");
}

TEST(ProfileErrors, NonPositiveLimitsAndBadChoices) {
  expect_contains(profile_error(replaced(paper_profile_text(), "saturation_limit = 4.0",
                                         "saturation_limit = 0")),
                  "axis[0].saturation_limit = 0: must be > 0");
  expect_contains(profile_error(replaced(paper_profile_text(), "length_unit = \"arbitrary\"",
                                         "length_unit = \"inch\"")),
                  "length_unit = \"inch\": must be one of \"m\", \"mm\", \"um\", \"arbitrary\"");
  expect_contains(profile_error(replaced(paper_profile_text(), "model = \"zero\"", "model = 3")),
                  "homology.model = 3: must be a string");
}

TEST(ProfileErrors, SyntaxErrorHasLineAndColumn) {
  const auto message = profile_error("name = \"x\"\nlength_unit = \n");
  expect_contains(message, "bad.toml:2:");
  expect_contains(message, "TOML syntax error");
}

TEST(ProfileErrors, SineHomologyNeedsItsParametersPerRadiator) {
  std::string text = read_file(std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-2024.toml");
  text = replaced(text, "homology_phase_deg = 67.690\n", "");
  try {
    parse_profile(text, "bad.toml");
    FAIL();
  } catch (const ConfigError& e) {
    expect_contains(e.what(), "radiator[1].homology_phase_deg: missing required key");
  }
}

// ---------------------------------------------------------------- scenarios

std::string paper_scenario_text() {
  return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/paper.toml");
}

std::string scenario_error(const std::string& text, const std::string& profile = "nobeyama45m-paper") {
  try {
    parse_scenario(text, "bad-scenario.toml", load_profile(profile));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenarios, PaperScenarioIsThePapersDisturbance) {
  const auto sut = load_scenario("paper", load_profile("nobeyama45m-paper"));
  EXPECT_DOUBLE_EQ(sut.duration_s(), 90.0);
  Eigen::VectorXd w(5);
  sut.disturbance(15.0, w);
  EXPECT_DOUBLE_EQ(w(4), 6.98);  // 10 * 0.698
  sut.disturbance(75.0, w);
  EXPECT_DOUBLE_EQ(w(2), 4.48);  // 20 * 0.224
  sut.disturbance(45.0, w);
  EXPECT_EQ(w.norm(), 0.0);
  EXPECT_EQ(sut.segment_boundaries().size(), 10U);  // 0, 10, ..., 80, 90
}

TEST(Scenarios, EveryShippedScenarioLoadsOnItsProfile) {
  EXPECT_NO_THROW(load_scenario("steps-ramps-sines", load_profile("nobeyama45m-paper")));
  const auto wind = load_scenario("wind-2024", load_profile("nobeyama45m-2024"));
  EXPECT_NEAR(wind.elevation_rad(300.0), control::deg_to_rad(50.0), 1e-12);
  EXPECT_DOUBLE_EQ(wind.noise_sigma()(0), 0.008);
}

TEST(Scenarios, LengthsAreConvertedToTheProfilesUnit) {
  std::string text = read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/wind-2024.toml");
  text = replaced(text, "length_unit = \"mm\"", "length_unit = \"um\"");
  const auto sut = parse_scenario(text, "um.toml", load_profile("nobeyama45m-2024"));
  EXPECT_NEAR(sut.noise_sigma()(0), 0.008e-3, 1e-18);  // 0.008 um in mm
}

TEST(ScenarioErrors, EachIsNamed) {
  expect_contains(scenario_error(replaced(paper_scenario_text(), "direction = \"w1\"", "direction = \"w3\"")),
                  "disturbance[0].direction = \"w3\": no such entry in [directions] (known: w1, w2)");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "radiator_count = 5", "radiator_count = 4")),
                  "radiator_count = 4: profile 'nobeyama45m-paper' has 5 radiators");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "kind = \"constant\"", "kind = \"square\"")),
                  "disturbance[0].kind = \"square\": must be one of");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "end_s = 20.0", "end_s = 5.0")),
                  "disturbance[0].end_s = 5: must be after start_s");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "w1 = [0.435, 0.302, 0.302, 0.376, 0.698]",
                                          "w1 = [0.435, 0.302]")),
                  "directions.w1 = [0.435, 0.302]: has 2 entries, expected 5");
  expect_contains(scenario_error(paper_scenario_text(), "nobeyama45m-2024"),
                  "length_unit = \"arbitrary\": cannot be converted to the profile's length unit \"mm\"");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "constant_deg = 45.0", "constant_deg = 45.0\ntrack = [[0.0, 1.0]]")),
                  "elevation: give exactly one of");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "amplitude = 10.0", "amplitude = 10.0\ncolour = \"red\"")),
                  "disturbance[0].colour = \"red\": unknown key");
}

}  // namespace
}  // namespace mao::config

namespace mao::config {
namespace {

std::string schedule_error(const std::string& text) {
  try {
    parse_offset_schedule(text, "offsets.toml", load_profile("nobeyama45m-2024"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OffsetSchedule, ExampleFileReadsTimesInUtcAndOffsetsByRadiatorName) {
  // Arrange: 19:00 JST = 10:00 UTC; Unix times from Python's datetime:
  // 2026-12-13T10:00Z = 1797156000 s, 10:30Z = 1797157800 s, 11:00Z = 1797159600 s.
  const auto profile = load_profile("nobeyama45m-2024");  // radiators c t r b l, mm
  // Act
  const auto s = load_offset_schedule(std::string(MAO_SOURCE_DIR) + "/deploy/offsets/example.toml", profile);
  // Assert
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s.entries()[0].from_ns, 1797156000LL * 1'000'000'000);
  EXPECT_EQ(s.entries()[1].from_ns, 1797157800LL * 1'000'000'000);
  EXPECT_EQ(s.entries()[2].from_ns, 1797159600LL * 1'000'000'000);
  Eigen::VectorXd first(5), second(5);
  first << 0.10, 0.0, -0.05, 0.0, 0.0;   // c t r b l, mm (the profile's unit)
  second << 0.20, 0.0, 0.0, 0.05, 0.0;
  EXPECT_NEAR((s.entries()[0].offset - first).norm(), 0.0, 1e-15);
  EXPECT_NEAR((s.entries()[1].offset - second).norm(), 0.0, 1e-15);
  EXPECT_EQ(s.entries()[2].offset.norm(), 0.0);
}

TEST(OffsetSchedule, UnitsAreConvertedToTheProfilesUnit) {
  const auto s = parse_offset_schedule(
      "length_unit = \"um\"\n[[offset]]\nfrom = 2026-12-13T10:00:00Z\nepl = { l = 25.0 }\n", "um.toml",
      load_profile("nobeyama45m-2024"));
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR(s.entries()[0].offset(4), 0.025, 1e-15);  // 25 um = 0.025 mm
}

TEST(OffsetSchedule, LookupIsStepwiseFromEachEntrysTime) {
  control::OffsetSchedule s(2, {{100, Eigen::Vector2d(1.0, 0.0)}, {200, Eigen::Vector2d(0.0, 2.0)}});
  EXPECT_EQ(s.at(99), nullptr);  // before the first: no offset
  ASSERT_NE(s.at(100), nullptr);
  EXPECT_EQ((*s.at(100))(0), 1.0);
  EXPECT_EQ((*s.at(199))(0), 1.0);
  EXPECT_EQ((*s.at(200))(1), 2.0);
  EXPECT_EQ((*s.at(1'000'000))(1), 2.0);
  EXPECT_EQ(control::OffsetSchedule().at(0), nullptr);
  EXPECT_THROW(control::OffsetSchedule(2, {{100, Eigen::Vector2d(1, 0)}, {100, Eigen::Vector2d(1, 0)}}),
               std::invalid_argument);
  EXPECT_THROW(control::OffsetSchedule(3, {{100, Eigen::Vector2d(1, 0)}}), std::invalid_argument);
  EXPECT_THROW(control::OffsetSchedule(2, {{100, Eigen::Vector2d(NAN, 0)}}), std::invalid_argument);
}

TEST(OffsetSchedule, EachMistakeIsNamed) {
  const std::string head = "length_unit = \"mm\"\n[[offset]]\n";
  expect_contains(schedule_error(head + "from = 2026-12-13T10:00:00\nepl = { c = 1.0 }\n"),
                  "needs its UTC offset");
  expect_contains(schedule_error(head + "from = \"tonight\"\nepl = { c = 1.0 }\n"), "must be a date-time");
  expect_contains(schedule_error(head + "from = 2026-12-13T10:00:00Z\nepl = { x = 1.0 }\n"),
                  "no radiator of that name in profile 'nobeyama45m-2024' (known: c, t, r, b, l)");
  expect_contains(schedule_error(head + "from = 2026-12-13T10:00:00Z\nepl = { c = nan }\n"), "offset[0].epl.c");
  expect_contains(schedule_error(head + "from = 2026-12-13T10:00:00Z\nepl = {}\n[[offset]]\n"
                                        "from = 2026-12-13T09:00:00Z\nepl = {}\n"),
                  "must be after the previous entry's time");
  expect_contains(schedule_error(head + "from = 2026-12-13T10:00:00Z\nepl = {}\nspeed = 2\n"), "speed");
  expect_contains(schedule_error("length_unit = \"mm\"\n"), "offset");
  expect_contains(schedule_error("length_unit = \"furlong\"\n[[offset]]\nfrom = 2026-12-13T10:00:00Z\nepl = {}\n"),
                  "length_unit");
}

}  // namespace
}  // namespace mao::config
