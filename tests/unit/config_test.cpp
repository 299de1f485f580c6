// Tests of the configuration layer: the shipped profiles and scenarios load
// with the numbers of their sources, and every kind of bad configuration is
// refused with a message naming the file, the key and the value.

#include <gtest/gtest.h>

#include <algorithm>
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

// The length unit as a type (control/length_unit.hpp): names as in the
// files, scales by definition of the units, arbitrary converting only to itself.
TEST(LengthUnit, NamesScalesAndConversions) {
  using control::LengthUnit;
  for (LengthUnit u : control::kLengthUnits) EXPECT_EQ(control::length_unit_from(control::to_string(u)), u);
  EXPECT_FALSE(control::length_unit_from("inch").has_value());
  EXPECT_EQ(control::metres_per(LengthUnit::kMillimetre), 1e-3);
  EXPECT_FALSE(control::metres_per(LengthUnit::kArbitrary).has_value());
  EXPECT_EQ(control::wire_metres_per(LengthUnit::kArbitrary), 1.0);
  EXPECT_DOUBLE_EQ(*control::conversion_factor(LengthUnit::kMillimetre, LengthUnit::kMicrometre), 1e3);  // 1 mm = 1000 um
  EXPECT_DOUBLE_EQ(*control::conversion_factor(LengthUnit::kMetre, LengthUnit::kMillimetre), 1e3);
  EXPECT_EQ(control::conversion_factor(LengthUnit::kArbitrary, LengthUnit::kArbitrary), 1.0);
  EXPECT_FALSE(control::conversion_factor(LengthUnit::kArbitrary, LengthUnit::kMetre).has_value());
  EXPECT_FALSE(control::conversion_factor(LengthUnit::kMillimetre, LengthUnit::kArbitrary).has_value());
  EXPECT_EQ(metres_per_unit(LengthUnit::kMicrometre), 1e-6);
  EXPECT_EQ(metres_per_unit("arbitrary"), 1.0);
  EXPECT_THROW(metres_per_unit("furlong"), ConfigError);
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
  EXPECT_EQ(sut.length_unit, mao::control::LengthUnit::kMillimetre);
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

// Names are what an operator types values by (maoctl NAME=VALUE,...) and
// what services list in their status detail (axes=Z,X): a name that would
// break either is refused.
TEST(ProfileErrors, AxisAndRadiatorNamesArePlainWords) {
  expect_contains(profile_error(replaced(paper_profile_text(), "name = \"Z\"", "name = \"Z,1\"")),
                  "axis name \"Z,1\": use letters, digits, '_', '-' and '.' only");
  expect_contains(profile_error(replaced(paper_profile_text(), "name = \"r1\"", "name = \"r 1\"")),
                  "radiator name \"r 1\": use letters, digits, '_', '-' and '.' only");
  expect_contains(profile_error(replaced(paper_profile_text(), "name = \"r1\"", "name = \"r=1\"")),
                  "radiator name \"r=1\"");
  EXPECT_EQ(profile_error(replaced(paper_profile_text(), "name = \"r1\"", "name = \"feed_1.a-b\"")), "");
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

// ------------------------------------------- numbers that are not finite or absurd

std::string steps_text() {
  return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/steps-ramps-sines.toml");
}
std::string wind_text() { return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/wind-2024.toml"); }

// "<line>:<column>" of the value in the first "<key> = <value>" line of `text`
// (1-based, as toml++ reports a value's position), counted here by hand.
std::string value_position(const std::string& text, const std::string& assignment) {
  const auto at = text.find(assignment);
  EXPECT_NE(at, std::string::npos) << assignment;
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  const auto line_start = text.rfind('\n', at) + 1;  // npos + 1 == 0 on the first line
  const auto column = at - line_start + assignment.find('=') + 3;
  return std::to_string(line) + ":" + std::to_string(column);
}

// Issue 9, as seen: a scenario with amplitude = inf or 1e308 was accepted (mao-sim
// exited 0 and called the inf segment "converged to 0").
TEST(ScenarioErrors, InfiniteOrHugeAmplitudeIsRefusedWithItsPosition) {
  const std::string text = paper_scenario_text();
  const std::string where = "bad-scenario.toml:" + value_position(text, "amplitude = 10.0") + ": ";
  EXPECT_EQ(scenario_error(replaced(text, "amplitude = 10.0", "amplitude = inf")),
            where + "disturbance[0].amplitude = inf: must be finite");
  EXPECT_EQ(scenario_error(replaced(text, "amplitude = 10.0", "amplitude = -inf")),
            where + "disturbance[0].amplitude = -inf: must be finite");
  EXPECT_EQ(scenario_error(replaced(text, "amplitude = 10.0", "amplitude = 1e308")),
            where + "disturbance[0].amplitude = 1e+308: must be within +-1e9 (a larger number is a mistake and "
                    "could overflow the loop's arithmetic)");
  // The bound itself is accepted: 1e9 x the largest entry of w1 (0.698) = 6.98e8.
  EXPECT_EQ(scenario_error(replaced(text, "amplitude = 10.0", "amplitude = 1e9")), "");
  EXPECT_NE(scenario_error(replaced(text, "amplitude = 10.0", "amplitude = 1.000001e9")), "");
}

struct BadNumberCase {
  const char* file;     // "steps" or "wind"
  const char* from;     // text replaced
  const char* to_head;  // what precedes the bad value in the replacement
  const char* to_tail;  // what follows it
  const char* key;      // the key path the message names
};

TEST(ScenarioErrors, EveryNumericKeyRefusesNanInfinitiesAndHugeValues) {
  const BadNumberCase cases[] = {
      {"steps", "duration_s = 120.0", "duration_s = ", "", "duration_s = "},
      {"steps", "start_s = 5.0", "start_s = ", "", "disturbance[0].start_s = "},
      {"steps", "amplitude = 1.0", "amplitude = ", "", "disturbance[0].amplitude = "},
      {"steps", "rate_per_s = 0.05", "rate_per_s = ", "", "disturbance[1].rate_per_s = "},
      {"steps", "frequency_hz = 0.02", "frequency_hz = ", "", "disturbance[2].frequency_hz = "},
      {"steps", "phase_deg = 90.0", "phase_deg = ", "", "disturbance[3].phase_deg = "},
      {"steps", "constant_deg = 45.0", "constant_deg = ", "", "elevation.constant_deg = "},
      {"steps", "sigma = 0.005", "sigma = ", "", "noise.sigma = "},
      {"steps", "focus = [1.960,", "focus = [", ",", "directions.focus = ["},
      {"wind", "rms = 0.2 ", "rms = ", " ", "disturbance[0].rms = "},
      {"wind", "corner_frequency_hz = 0.05", "corner_frequency_hz = ", "", "disturbance[0].corner_frequency_hz = "},
      {"wind", "track = [[0.0, 30.0]", "track = [[0.0, ", "]", "elevation.track[0] = [0, "},
  };
  for (const auto& c : cases) {
    const bool steps = std::string(c.file) == "steps";
    const std::string text = steps ? steps_text() : wind_text();
    const std::string profile = steps ? "nobeyama45m-paper" : "nobeyama45m-2024";
    const bool in_array = std::string(c.to_tail) == "," || std::string(c.to_tail) == "]";
    for (const std::string bad : {"inf", "-inf", "nan", "1e308"}) {
      const std::string message =
          scenario_error(replaced(text, c.from, std::string(c.to_head) + bad + c.to_tail), profile);
      expect_contains(message, std::string("bad-scenario.toml:"));
      expect_contains(message, c.key);
      const std::string reason = bad == "nan"     ? "must be a number, not NaN"
                                 : bad == "1e308" ? "must be within +-1e9"
                                                  : "must be finite";
      expect_contains(message, in_array ? ": entry " : std::string(c.key) + (bad == "1e308" ? "1e+308" : bad));
      expect_contains(message, reason);
    }
  }
}

TEST(Scenarios, AnInfiniteEndIsAComponentThatNeverEnds) {
  // The paper's first segment, 10 w1 on [10, 20) s, with end_s = inf: still on at 45 s.
  const auto sut = parse_scenario(replaced(paper_scenario_text(), "end_s = 20.0", "end_s = inf"), "step.toml",
                                  load_profile("nobeyama45m-paper"));
  Eigen::VectorXd w(5);
  sut.disturbance(45.0, w);
  EXPECT_DOUBLE_EQ(w(4), 6.98);  // 10 x 0.698
  expect_contains(scenario_error(replaced(paper_scenario_text(), "end_s = 20.0", "end_s = -inf")),
                  "disturbance[0].end_s = -inf: must be finite or inf (no limit), not -inf");
  expect_contains(scenario_error(replaced(paper_scenario_text(), "end_s = 20.0", "end_s = 1e308")),
                  "disturbance[0].end_s = 1e+308: must be within +-1e9");
}

TEST(ScenarioErrors, LengthsInTheProfilesUnitAreBoundedToo) {
  // wind-2024 in metres on the 2024 profile (mm): its thermal ramp at 1e4 m/s
  // over 600 s along focus (largest entry 1.8) reaches, by hand,
  // 1e4 x 1e3 mm/m x 600 s x 1.8 = 1.08e10 mm: beyond 1e9.
  std::string text = replaced(wind_text(), "length_unit = \"mm\"", "length_unit = \"m\"");
  expect_contains(scenario_error(replaced(text, "rate_per_s = 0.0005", "rate_per_s = 1e4"), "nobeyama45m-2024"),
                  "disturbance[2].rate_per_s = 10000: its largest entry of w (rate_per_s x time ramped x direction, "
                  "in the profile's unit) is 1.08e+10, beyond +-1e9");
  // 100 m/s reaches 1.08e8 mm: accepted.
  EXPECT_EQ(scenario_error(replaced(text, "rate_per_s = 0.0005", "rate_per_s = 100"), "nobeyama45m-2024"), "");
  // rms 1e7 m along focus: 1e7 x 1e3 x 1.8 = 1.8e10 mm.
  expect_contains(scenario_error(replaced(text, "rms = 0.2 ", "rms = 1e7 "), "nobeyama45m-2024"),
                  "disturbance[0].rms = 1e+07: its largest rms entry of w (rms x direction, in the profile's unit) "
                  "is 1.8e+10, beyond +-1e9");
  // noise sigma 1e7 m = 1e10 mm.
  expect_contains(scenario_error(replaced(text, "sigma = 0.008", "sigma = 1e7"), "nobeyama45m-2024"),
                  "noise.sigma = 1e+07: in the profile's unit it is 1e+10, beyond +-1e9");
}

TEST(ScenarioErrors, VonKarmanSeriesAreBoundedInSamplesAndSinusoids) {
  // 600 s at 1e-5 s: 6e7 samples (480 MB a series), over the 1e7 bound.
  expect_contains(scenario_error(replaced(wind_text(), "corner_frequency_hz = 0.05",
                                          "corner_frequency_hz = 0.05\nsample_interval_s = 1e-5"),
                                 "nobeyama45m-2024"),
                  "disturbance[0].sample_interval_s = 1e-05: gives a series of 6e+07 samples over 600 s "
                  "(duration / sample_interval_s): at most 1e7");
  // 2^40 sinusoids would have been cast to int.
  expect_contains(scenario_error(replaced(wind_text(), "seed = 11", "seed = 11\ncomponents = 1099511627776"),
                                 "nobeyama45m-2024"),
                  "disturbance[0].components = 1099511627776: must be at most 100000 sinusoids");
}

TEST(ProfileErrors, EveryNumericKeyRefusesInfinitiesAndHugeValues) {
  const std::string paper = paper_profile_text();
  const std::string p2024 = read_file(std::string(MAO_SOURCE_DIR) + "/deploy/profiles/nobeyama45m-2024.toml");
  struct Case {
    const std::string* text;
    const char* from;
    const char* key;
  };
  const Case cases[] = {
      {&paper, "sample_interval_s = 0.001", "controller.sample_interval_s"},
      {&paper, "time_constant_s = 0.2", "axis[0].time_constant_s"},
      {&paper, "integral_gain_per_s = 1.57", "axis[0].integral_gain_per_s"},
      {&paper, "proportional_gain = 0.316", "axis[0].proportional_gain"},
      {&paper, "saturation_limit = 4.0", "axis[0].saturation_limit"},
      {&p2024, "step_min = 0.05", "axis[0].step_min"},
      {&p2024, "homology_amplitude = 52.957", "radiator[0].homology_amplitude"},
      {&p2024, "homology_offset = -11.955", "radiator[0].homology_offset"},
  };
  for (const auto& c : cases) {
    const std::string key = std::string(c.from).substr(0, std::string(c.from).find(" ="));
    for (const std::string bad : {"inf", "-inf"}) {
      expect_contains(profile_error(replaced(*c.text, c.from, key + " = " + bad)),
                      std::string(c.key) + " = " + bad + ": must be finite");
    }
    expect_contains(profile_error(replaced(*c.text, c.from, key + " = 1e308")),
                    std::string(c.key) + " = 1e+308: must be within +-1e9");
  }
  expect_contains(profile_error(replaced(paper, "[1.960, -0.259]", "[1.960, inf]")),
                  "radiator[0].measurement_row = [1.96, inf]: entry 1 must be finite");
  expect_contains(profile_error(replaced(paper, "[1.960, -0.259]", "[1e308, -0.259]")),
                  "radiator[0].measurement_row = [1e+308, -0.259]: entry 0 must be within +-1e9");
  // travel_limit and step_max: +inf is "no limit" (their default); -inf and 1e308 are not.
  EXPECT_EQ(profile_error(replaced(p2024, "travel_limit = 24.0", "travel_limit = inf")), "");
  EXPECT_EQ(profile_error(replaced(p2024, "step_max = 0.300", "step_max = inf")), "");
  expect_contains(profile_error(replaced(p2024, "travel_limit = 24.0", "travel_limit = -inf")),
                  "axis[0].travel_limit = -inf: must be finite or inf (no limit), not -inf");
  expect_contains(profile_error(replaced(p2024, "step_max = 0.300", "step_max = 1e308")),
                  "axis[0].step_max = 1e+308: must be within +-1e9");
}

// Issue 9, as seen: a directory given as a profile said "name: missing required key".
TEST(Profiles, ADirectoryOrADeviceIsRefusedAsSuchNotReadAsAnEmptyProfile) {
  const std::string dir = std::string(MAO_SOURCE_DIR) + "/deploy/profiles";
  auto error_of = [](auto load) -> std::string {
    try {
      load();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of([&] { load_profile(dir); }), dir + ": is a directory, not a profile file");
  EXPECT_EQ(error_of([&] { load_profile(dir + "/"); }), dir + "/: is a directory, not a profile file");
  EXPECT_EQ(error_of([] { load_profile("/dev/null"); }),
            "/dev/null: is not a regular file (a device, fifo or socket), not a profile file");
  const auto profile = load_profile("nobeyama45m-paper");
  const std::string scenarios = std::string(MAO_SOURCE_DIR) + "/deploy/scenarios";
  EXPECT_EQ(error_of([&] { load_scenario(scenarios, profile); }), scenarios + ": is a directory, not a scenario file");
  EXPECT_EQ(error_of([&] { load_offset_schedule(dir, profile); }),
            dir + ": is a directory, not an EPL offset schedule file");
  EXPECT_EQ(error_of([] { load_profile("/nonexistent/x.toml"); }),
            "/nonexistent/x.toml: cannot open profile file: no such file");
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

TEST(OffsetSchedule, InfiniteOrHugeOffsetsAreRefused) {
  const std::string head = "length_unit = \"m\"\n[[offset]]\nfrom = 2026-12-13T10:00:00Z\n";
  expect_contains(schedule_error(head + "epl = { c = inf }\n"), "offset[0].epl.c = inf: must be finite");
  // 1e7 m is 1e10 mm in the 2024 profile's unit.
  expect_contains(schedule_error(head + "epl = { c = 1e7 }\n"),
                  "offset[0].epl.c = 1e+07: in the profile's unit it is 1e+10, beyond +-1e9");
}

}  // namespace
}  // namespace mao::config
