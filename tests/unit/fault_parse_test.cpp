// [[fault]] entries in scenario files: every kind parses with its keys, in
// the profile's unit, and every kind of bad entry is refused with a message
// naming the file, the key and the value (the scenario files' strict rules).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "config/loader.hpp"
#include "scenario/fault.hpp"

namespace mao::config {
namespace {

using scenario::FaultKind;
using scenario::Param;
using scenario::TargetClass;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The paper scenario (arbitrary unit, 90 s, radiators r1..r5, axes Z, X) with `faults` appended.
std::string paper_with(const std::string& faults) {
  return read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/paper.toml") + "\n" + faults;
}

scenario::Scenario parse(const std::string& text, const std::string& profile = "nobeyama45m-paper") {
  return parse_scenario(text, "faults.toml", load_profile(profile));
}

std::string error_of(const std::string& text, const std::string& profile = "nobeyama45m-paper") {
  try {
    parse(text, profile);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "message: " << text << "\nexpected to contain: " << part;
}

TEST(FaultParse, AScenarioWithoutFaultsHasNone) { EXPECT_TRUE(parse(paper_with("")).faults().empty()); }

TEST(FaultParse, EachKindReadsItsTargetWindowAndKeys) {
  const auto sut = parse(paper_with(R"(
[[fault]]
kind = "feed-invalid"
target = "radiator:r3"
start_s = 12.0
duration_s = 3.0

[[fault]]
id = "bias-all"
kind = "feed-bias"
target = "radiator:*"
start_s = 20.0
end_s = inf
bias = 0.25

[[fault]]
kind = "feed-spikes"
target = "radiator:r1"
start_s = 1.0
end_s = 2.0
amplitude = 5.0
every = 3

[[fault]]
kind = "feed-nonfinite"
target = "radiator:r5"
start_s = 1.0
end_s = 2.0
value = "-inf"

[[fault]]
kind = "timestamp-jump"
start_s = 30.0
offset_s = 2.5

[[fault]]
kind = "axis-stalled"
target = "axis:X"
start_s = 40.0
end_s = 45.0

[[fault]]
kind = "samples-dropped"
target = "sensor"
start_s = 10.0
end_s = 11.0
fraction = 0.5
seed = 42

[[fault]]
kind = "process-kill"
target = "service:controller"
start_s = 50.0
end_s = 52.0
description = "the controller killed and restarted"
)"));
  const auto& f = sut.faults();
  ASSERT_EQ(f.size(), 8u);
  EXPECT_EQ(f[0].id, "fault[0]");
  EXPECT_EQ(f[0].kind, FaultKind::kFeedInvalid);
  EXPECT_EQ(f[0].target.target_class, TargetClass::kRadiator);
  EXPECT_EQ(f[0].target.index, 2);  // r3
  EXPECT_EQ(f[0].target.text(), "radiator:r3");
  EXPECT_DOUBLE_EQ(f[0].start_s, 12.0);
  EXPECT_DOUBLE_EQ(f[0].end_s, 15.0);  // start + duration
  EXPECT_EQ(f[1].id, "bias-all");
  EXPECT_TRUE(f[1].target.all());
  EXPECT_TRUE(std::isinf(f[1].end_s));
  EXPECT_DOUBLE_EQ(f[1].param(Param::kAmount), 0.25);
  EXPECT_DOUBLE_EQ(f[2].param(Param::kCount), 3.0);
  EXPECT_DOUBLE_EQ(f[2].param(Param::kFraction), 0.0);
  EXPECT_TRUE(std::isinf(f[3].param(Param::kAmount)) && f[3].param(Param::kAmount) < 0);
  EXPECT_TRUE(f[4].instant());
  EXPECT_DOUBLE_EQ(f[4].end_s, 30.0);
  EXPECT_EQ(f[4].target.text(), "sensor");  // the default target of a sensor kind
  EXPECT_DOUBLE_EQ(f[4].param(Param::kOffsetS), 2.5);
  EXPECT_EQ(f[5].target.index, 1);  // X is the second axis
  EXPECT_EQ(f[6].seed, 42u);
  EXPECT_DOUBLE_EQ(f[6].param(Param::kFraction), 0.5);
  EXPECT_TRUE(f[7].is_runner_fault());
  EXPECT_EQ(f[7].target.name, "controller");
  EXPECT_EQ(f[7].description, "the controller killed and restarted");
  EXPECT_FALSE(f[0].is_runner_fault());
  EXPECT_EQ(f[0].applied_by(), scenario::FaultApplier::kEplSource);
  EXPECT_EQ(f[5].applied_by(), scenario::FaultApplier::kDrive);
}

TEST(FaultParse, LengthsAreConvertedToTheProfilesUnit) {
  // A scenario in um on the 2024 profile (mm): a bias of 50 um is 0.05 mm.
  const std::string text = R"(
name = "um"
length_unit = "um"
duration_s = 10.0
radiator_count = 5

[elevation]
constant_deg = 45.0
[[fault]]
kind = "feed-bias"
target = "radiator:c"
start_s = 1.0
end_s = 2.0
bias = 50.0

[[fault]]
kind = "travel-reduced"
target = "axis:Z"
start_s = 1.0
end_s = 2.0
limit = 2000.0
)";
  const auto sut = parse(text, "nobeyama45m-2024");
  ASSERT_EQ(sut.faults().size(), 2u);
  EXPECT_NEAR(sut.faults()[0].param(Param::kAmount), 0.05, 1e-15);
  EXPECT_NEAR(sut.faults()[1].param(Param::kAmount), 2.0, 1e-12);
}

TEST(FaultParse, EveryKindHasASpecAndARoundTripName) {
  for (std::size_t k = 0; k < scenario::kFaultKindCount; ++k) {
    const auto kind = static_cast<FaultKind>(k);
    const auto& spec = scenario::kind_spec(kind);
    EXPECT_EQ(spec.kind, kind);
    EXPECT_EQ(scenario::fault_kind_from(spec.name), kind) << spec.name;
  }
  EXPECT_FALSE(scenario::fault_kind_from("feed-exploded"));
}

TEST(FaultParse, OverlappingWindowsAreAllowed) {
  const auto sut = parse(paper_with(R"(
[[fault]]
kind = "feed-bias"
target = "radiator:r1"
start_s = 10.0
end_s = 30.0
bias = 1.0

[[fault]]
kind = "feed-drift"
target = "radiator:r1"
start_s = 15.0
end_s = 20.0
rate_per_s = 0.1
)"));
  EXPECT_EQ(sut.faults().size(), 2u);
}

struct BadFault {
  const char* entry;     // the [[fault]] table's body
  const char* expected;  // a part of the message
};

TEST(FaultErrors, EachIsRefusedNamingTheKeyAndTheValue) {
  const BadFault cases[] = {
      {"kind = \"feed-exploded\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0",
       "fault[0].kind = \"feed-exploded\": unknown fault kind (known: feed-invalid, feed-frozen,"},
      {"kind = \"feed-invalid\"\ntarget = \"radiator:q\"\nstart_s = 1.0\nend_s = 2.0",
       "fault[0].target = \"radiator:q\": no radiator \"q\" in the profile (known: r1, r2, r3, r4, r5, or * for every "
       "one) (kind feed-invalid)"},
      {"kind = \"axis-stalled\"\ntarget = \"axis:Y\"\nstart_s = 1.0\nend_s = 2.0",
       "fault[0].target = \"axis:Y\": no axis \"Y\" in the profile (known: Z, X"},
      {"kind = \"axis-stalled\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0",
       "fault[0].target = \"radiator:r1\": this kind's target is \"axis:<name>\" or \"axis:*\" (kind axis-stalled)"},
      {"kind = \"feed-invalid\"\nstart_s = 1.0\nend_s = 2.0", "fault[0].target: missing required key"},
      {"kind = \"process-kill\"\ntarget = \"service:sequencer\"\nstart_s = 1.0\nend_s = 2.0",
       "fault[0].target = \"service:sequencer\": no service \"sequencer\" (known: controller, actuator,"},
      {"kind = \"sensor-silent\"\ntarget = \"sensor:main\"\nstart_s = 1.0\nend_s = 2.0",
       "this kind's target is \"sensor\", without a name"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\nbias = 1.0\ncolour = \"red\"",
       "fault[0].colour = \"red\": unknown key (known here:"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0", "fault[0].bias: missing required key"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 5.0\nend_s = 2.0\nbias = 1.0",
       "fault[0].end_s = 2: must be after start_s (a bad window)"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nbias = 1.0",
       "fault[0]: fault feed-bias needs exactly one of end_s (inf: until the scenario ends) or duration_s"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\nduration_s = 1.0\nbias = 1.0",
       "needs exactly one of end_s"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = -1.0\nend_s = 2.0\nbias = 1.0",
       "fault[0].start_s = -1: must be >= 0"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 95.0\nend_s = 99.0\nbias = 1.0",
       "fault[0].start_s = 95: must be before the scenario ends (duration_s = 90)"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nduration_s = 0.0\nbias = 1.0",
       "fault[0].duration_s = 0: must be > 0"},
      {"kind = \"feed-bias\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\nbias = nan",
       "fault[0].bias = nan: must be a number, not NaN"},
      {"kind = \"samples-dropped\"\nstart_s = 1.0\nend_s = 2.0\nfraction = 1.5",
       "fault[0].fraction = 1.5: must be a probability in (0, 1]"},
      {"kind = \"drive-slow\"\ntarget = \"axis:Z\"\nstart_s = 1.0\nend_s = 2.0\nfactor = -2.0",
       "fault[0].factor = -2: must be > 0"},
      {"kind = \"feed-spikes\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\namplitude = 1.0",
       "fault[0]: fault feed-spikes needs exactly one of every (every N-th sample) or probability"},
      {"kind = \"feed-spikes\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\namplitude = 1.0\nevery = 2.5",
       "fault[0].every = 2.5: must be an integer >= 1"},
      {"kind = \"feed-nonfinite\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\nvalue = \"zero\"",
       "fault[0].value = \"zero\": must be one of \"nan\", \"inf\", \"-inf\""},
      {"kind = \"timestamp-jump\"\nstart_s = 1.0\nend_s = 2.0\noffset_s = 1.0",
       "fault[0].end_s = 2: kind timestamp-jump is instantaneous (it happens once, at start_s): no end_s or duration_s"},
      {"kind = \"feed-frozen\"\ntarget = \"radiator:r1\"\nstart_s = 1.0\nend_s = 2.0\nseed = 3",
       "fault[0].seed = 3: unknown key"},  // a kind without randomness takes no seed
  };
  for (const auto& c : cases) {
    const std::string message = error_of(paper_with(std::string("[[fault]]\n") + c.entry + "\n"));
    expect_contains(message, c.expected);
    expect_contains(message, "faults.toml:");
  }
}

TEST(FaultErrors, AnIdUsedTwiceIsRefused) {
  const std::string message = error_of(paper_with(R"(
[[fault]]
id = "x"
kind = "sensor-silent"
start_s = 1.0
end_s = 2.0

[[fault]]
id = "x"
kind = "sensor-silent"
start_s = 3.0
end_s = 4.0
)"));
  expect_contains(message, "fault[1].id = \"x\": is used by fault[0] too: fault ids are unique");
}

TEST(FaultErrors, TheScenarioItselfRefusesABadWindowOrTarget) {
  scenario::Fault f;
  f.id = "f";
  f.kind = FaultKind::kFeedBias;
  f.target.target_class = TargetClass::kRadiator;
  f.target.index = 7;  // of 5
  f.start_s = 1.0;
  f.end_s = 2.0;
  const auto make = [&] {
    return scenario::Scenario("s", "", 10.0, 5, {}, {{0.0, 0.5}}, Eigen::VectorXd::Zero(5), 1, {f});
  };
  try {
    make();
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    expect_contains(e.what(), "fault \"f\" (feed-bias): target index 7 out of range");
  }
  f.target.index = 0;
  f.end_s = 1.0;
  try {
    make();
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    expect_contains(e.what(), "fault \"f\" (feed-bias): needs end_s > start_s");
  }
}

}  // namespace
}  // namespace mao::config
