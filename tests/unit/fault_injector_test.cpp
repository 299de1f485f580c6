// The fault semantics (scenario/fault_injector.hpp): each kind acts on its
// target only and in its window only, with the values worked out by hand;
// randomness is reproducible for a seed; and the batch simulator applies
// them as the controller service does (a dropped sample is a held step, a
// stalled axis does not move).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "config/loader.hpp"
#include "scenario/fault_injector.hpp"
#include "sim/batch_simulator.hpp"

namespace mao::scenario {
namespace {

using VecB = Eigen::Matrix<bool, Eigen::Dynamic, 1>;

Fault fault(FaultKind kind, TargetClass cls, int index, double start, double end) {
  Fault f;
  f.id = std::string(to_string(kind)) + std::to_string(index);
  f.kind = kind;
  f.target.target_class = cls;
  f.target.index = index;
  f.target.name = index < 0 ? (cls == TargetClass::kRadiator || cls == TargetClass::kAxis ? "*" : "") : "n";
  f.start_s = start;
  f.end_s = kind_spec(kind).instant ? start : end;
  return f;
}

Fault feed(FaultKind kind, int radiator, double start = 1.0, double end = 2.0) {
  return fault(kind, TargetClass::kRadiator, radiator, start, end);
}
Fault sensor(FaultKind kind, double start = 1.0, double end = 2.0) {
  return fault(kind, TargetClass::kSensor, -1, start, end);
}

// One sample through the injector: y = base (m = 3), every feed valid, g_true = g.
struct Sample {
  Eigen::VectorXd y;
  VecB valid;
  EplFaultEffect effect;
};
Sample run(EplFaultInjector& sut, double t, Eigen::VectorXd y, const Eigen::VectorXd& g = Eigen::VectorXd::Zero(3)) {
  Sample s{std::move(y), VecB::Constant(3, true), {}};
  s.effect = sut.apply(t, s.y, s.valid, g);
  return s;
}
Eigen::VectorXd v3(double a, double b, double c) { return Eigen::Vector3d(a, b, c); }

TEST(EplFaults, FeedInvalidMarksOnlyItsFeedOnlyInItsWindow) {
  EplFaultInjector sut({feed(FaultKind::kFeedInvalid, 2)}, 3);
  EXPECT_TRUE(run(sut, 0.99, v3(1, 2, 3)).valid.all());
  const auto in = run(sut, 1.0, v3(1, 2, 3));
  EXPECT_TRUE(in.valid(0) && in.valid(1));
  EXPECT_FALSE(in.valid(2));
  EXPECT_EQ(in.y, v3(1, 2, 3));  // the value is untouched
  EXPECT_EQ(in.effect.faults_acting, 1);
  EXPECT_TRUE(run(sut, 2.0, v3(1, 2, 3)).valid.all());  // [start, end)
}

TEST(EplFaults, FrozenFeedRepeatsTheValueBeforeItsWindow) {
  EplFaultInjector sut({feed(FaultKind::kFeedFrozen, 0)}, 3);
  run(sut, 0.9, v3(5, 1, 1));
  EXPECT_EQ(run(sut, 1.0, v3(7, 2, 2)).y, v3(5, 2, 2));
  EXPECT_EQ(run(sut, 1.5, v3(9, 3, 3)).y, v3(5, 3, 3));
  EXPECT_EQ(run(sut, 2.0, v3(11, 4, 4)).y, v3(11, 4, 4));
}

TEST(EplFaults, BiasAndDriftByHand) {
  Fault bias = feed(FaultKind::kFeedBias, 1);
  bias.set(Param::kAmount, 0.25);
  Fault drift = feed(FaultKind::kFeedDrift, -1, 1.0, 3.0);  // every feed
  drift.set(Param::kAmount, 0.1);
  EplFaultInjector sut({bias, drift}, 3);
  EXPECT_EQ(run(sut, 0.5, v3(1, 1, 1)).y, v3(1, 1, 1));
  // t = 1.5: bias 0.25 on feed 1; drift 0.1 x 0.5 = 0.05 on every feed.
  const auto y = run(sut, 1.5, v3(1, 1, 1)).y;
  EXPECT_NEAR(y(0), 1.05, 1e-15);
  EXPECT_NEAR(y(1), 1.30, 1e-15);
  EXPECT_NEAR(y(2), 1.05, 1e-15);
  // t = 2.5: the bias ended, the drift is at 0.15.
  EXPECT_NEAR(run(sut, 2.5, v3(1, 1, 1)).y(1), 1.15, 1e-15);
  EXPECT_EQ(run(sut, 3.0, v3(1, 1, 1)).y, v3(1, 1, 1));
}

TEST(EplFaults, NoiseBurstHasItsSigmaOnItsFeedAndIsReproducibleForItsSeed) {
  Fault noise = feed(FaultKind::kFeedNoise, 0, 0.0, 1e9);
  noise.set(Param::kAmount, 2.0);
  noise.seed = 7;
  EplFaultInjector a({noise}, 3), b({noise}, 3);
  double sum = 0.0, sum2 = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const auto s = run(a, k, v3(0, 0, 0));
    EXPECT_EQ(s.y(1), 0.0);
    EXPECT_EQ(s.y(2), 0.0);
    EXPECT_EQ(run(b, k, v3(0, 0, 0)).y(0), s.y(0));  // same seed, same draws
    sum += s.y(0);
    sum2 += s.y(0) * s.y(0);
  }
  // Mean 0 within 4 standard errors (4 x 2 / sqrt(20000) = 0.057); sigma 2 within 3 %.
  EXPECT_NEAR(sum / n, 0.0, 0.057);
  EXPECT_NEAR(std::sqrt(sum2 / n), 2.0, 0.06);
  noise.seed = 8;
  EplFaultInjector c({noise}, 3);
  EXPECT_NE(run(c, 0, v3(0, 0, 0)).y(0), run(a, n, v3(0, 0, 0)).y(0));
}

TEST(EplFaults, NonFiniteValuesKeepTheFeedMarkedValid) {
  Fault nan = feed(FaultKind::kFeedNonFinite, 1);
  nan.set(Param::kAmount, std::numeric_limits<double>::quiet_NaN());
  Fault inf = feed(FaultKind::kFeedNonFinite, 2);
  inf.set(Param::kAmount, -std::numeric_limits<double>::infinity());
  EplFaultInjector sut({nan, inf}, 3);
  const auto s = run(sut, 1.2, v3(1, 2, 3));
  EXPECT_EQ(s.y(0), 1.0);
  EXPECT_TRUE(std::isnan(s.y(1)));
  EXPECT_TRUE(std::isinf(s.y(2)) && s.y(2) < 0);
  EXPECT_TRUE(s.valid.all());
}

TEST(EplFaults, SpikesOnEveryThirdSampleOfTheWindow) {
  Fault spikes = feed(FaultKind::kFeedSpikes, 0, 1.0, 2.0);
  spikes.set(Param::kAmount, 10.0);
  spikes.set(Param::kCount, 3.0);
  EplFaultInjector sut({spikes}, 3);
  std::vector<double> y0;
  for (double t = 0.8; t < 2.25; t += 0.1) y0.push_back(run(sut, t, v3(0, 0, 0)).y(0));
  // t = 0.8, 0.9 before; 1.0 .. 1.9 the 1st .. 10th samples: 3rd (1.2), 6th (1.5), 9th (1.8) spiked; 2.0.. after.
  const std::vector<double> expected{0, 0, 0, 0, 10, 0, 0, 10, 0, 0, 10, 0, 0, 0, 0};
  ASSERT_EQ(y0.size(), expected.size());
  EXPECT_EQ(y0, expected);
}

TEST(EplFaults, SamplesDroppedByFractionAndSilentDropsAll) {
  Fault half = sensor(FaultKind::kSamplesDropped, 0.0, 1e9);
  half.set(Param::kFraction, 0.5);
  half.seed = 3;
  EplFaultInjector sut({half}, 3);
  int dropped = 0;
  const int n = 10000;
  for (int k = 0; k < n; ++k) dropped += run(sut, k, v3(0, 0, 0)).effect.publish ? 0 : 1;
  EXPECT_NEAR(dropped, n / 2, 200);  // 4 standard deviations: 4 x sqrt(10000 x 0.25) = 200
  EplFaultInjector silent({sensor(FaultKind::kSensorSilent)}, 3);
  EXPECT_TRUE(run(silent, 0.5, v3(0, 0, 0)).effect.publish);
  EXPECT_FALSE(run(silent, 1.0, v3(0, 0, 0)).effect.publish);
  EXPECT_FALSE(run(silent, 1.99, v3(0, 0, 0)).effect.publish);
  EXPECT_TRUE(run(silent, 2.0, v3(0, 0, 0)).effect.publish);
}

TEST(EplFaults, DelayJitterSkewJumpAndSequenceReset) {
  Fault delay = sensor(FaultKind::kSampleDelay);
  delay.set(Param::kDelayS, 0.2);
  delay.set(Param::kJitterS, 0.1);
  Fault skew = sensor(FaultKind::kTimestampSkew, 1.0, 1.5);
  skew.set(Param::kOffsetS, -0.03);
  Fault jump = sensor(FaultKind::kTimestampJump, 1.2);
  jump.set(Param::kOffsetS, 5.0);
  Fault reset = sensor(FaultKind::kSequenceReset, 1.7);
  EplFaultInjector sut({delay, skew, jump, reset}, 3);
  const auto before = run(sut, 0.9, v3(0, 0, 0)).effect;
  EXPECT_EQ(before.delay_s, 0.0);
  EXPECT_EQ(before.time_offset_s, 0.0);
  const auto at1 = run(sut, 1.0, v3(0, 0, 0)).effect;
  EXPECT_GE(at1.delay_s, 0.2);
  EXPECT_LT(at1.delay_s, 0.3);
  EXPECT_DOUBLE_EQ(at1.time_offset_s, -0.03);
  EXPECT_DOUBLE_EQ(run(sut, 1.2, v3(0, 0, 0)).effect.time_offset_s, 4.97);  // the jump, once, plus the skew
  EXPECT_DOUBLE_EQ(run(sut, 1.3, v3(0, 0, 0)).effect.time_offset_s, -0.03);
  EXPECT_FALSE(run(sut, 1.6, v3(0, 0, 0)).effect.new_incarnation);
  EXPECT_TRUE(run(sut, 1.7, v3(0, 0, 0)).effect.new_incarnation);
  EXPECT_FALSE(run(sut, 1.8, v3(0, 0, 0)).effect.new_incarnation);  // once
  // The clock goes back before the instants (a looping player): they fire again.
  run(sut, 0.0, v3(0, 0, 0));
  EXPECT_DOUBLE_EQ(run(sut, 1.25, v3(0, 0, 0)).effect.time_offset_s, 4.97);
}

TEST(EplFaults, WrongHomologyModelAddsTheModelsError) {
  Fault wrong = fault(FaultKind::kHomologyWrongModel, TargetClass::kHomology, -1, 1.0, 2.0);
  wrong.set(Param::kFactor, 1.5);
  wrong.set(Param::kAmount, 0.1);
  EplFaultInjector sut({wrong}, 3);
  // y += (1.5 - 1) g + 0.1 with g = [2, -4, 0].
  const auto y = run(sut, 1.5, v3(1, 1, 1), v3(2, -4, 0)).y;
  EXPECT_NEAR(y(0), 2.1, 1e-15);
  EXPECT_NEAR(y(1), -0.9, 1e-15);
  EXPECT_NEAR(y(2), 1.1, 1e-15);
  EXPECT_EQ(run(sut, 2.5, v3(1, 1, 1), v3(2, -4, 0)).y, v3(1, 1, 1));
}

TEST(EplFaults, OverlappingWindowsComposeInFileOrder) {
  Fault bias = feed(FaultKind::kFeedBias, 0, 1.0, 3.0);
  bias.set(Param::kAmount, 1.0);
  Fault frozen = feed(FaultKind::kFeedFrozen, 0, 2.0, 4.0);
  Fault invalid = feed(FaultKind::kFeedInvalid, 0, 2.5, 3.5);
  EplFaultInjector sut({bias, frozen, invalid}, 3);
  EXPECT_EQ(run(sut, 1.5, v3(10, 0, 0)).y(0), 11.0);  // bias
  // At 2.0 the frozen feed repeats what was published before (11, biased) though y moved.
  EXPECT_EQ(run(sut, 2.0, v3(20, 0, 0)).y(0), 11.0);
  const auto s = run(sut, 2.7, v3(30, 0, 0));
  EXPECT_EQ(s.y(0), 11.0);
  EXPECT_FALSE(s.valid(0));
  EXPECT_EQ(s.effect.faults_acting, 3);
  EXPECT_EQ(run(sut, 4.0, v3(40, 0, 0)).y(0), 40.0);
}

TEST(EplFaults, OtherKindsAreNotKeptAndATargetBeyondTheRadiatorsIsRefused) {
  EplFaultInjector sut({fault(FaultKind::kAxisStalled, TargetClass::kAxis, 0, 0.0, 10.0),
                        fault(FaultKind::kElevationJump, TargetClass::kElevation, -1, 0.0, 10.0),
                        fault(FaultKind::kProcessKill, TargetClass::kService, -1, 0.0, 10.0)},
                       3);
  EXPECT_TRUE(sut.empty());
  EXPECT_THROW(EplFaultInjector({feed(FaultKind::kFeedBias, 3)}, 3), std::invalid_argument);
}

TEST(ElevationFaults, JumpsAddInTheirWindows) {
  Fault a = fault(FaultKind::kElevationJump, TargetClass::kElevation, -1, 1.0, 2.0);
  a.set(Param::kAmount, 5.0);
  Fault b = fault(FaultKind::kElevationJump, TargetClass::kElevation, -1, 1.5, 3.0);
  b.id = "b";
  b.set(Param::kAmount, -2.0);
  EXPECT_EQ(elevation_offset_deg({a, b}, 0.5), 0.0);
  EXPECT_EQ(elevation_offset_deg({a, b}, 1.2), 5.0);
  EXPECT_EQ(elevation_offset_deg({a, b}, 1.7), 3.0);
  EXPECT_EQ(elevation_offset_deg({a, b}, 2.5), -2.0);
}

// ------------------------------------------------------------------ the drive

Fault axis(FaultKind kind, int index, double start = 1.0, double end = 2.0) {
  return fault(kind, TargetClass::kAxis, index, start, end);
}

TEST(DriveFaults, StalledAxisDoesNotMoveTheOtherFollowsExactly) {
  DriveFaultInjector sut({axis(FaultKind::kAxisStalled, 1)}, Eigen::Vector2d(0.5, 0.25));
  Eigen::VectorXd p = Eigen::Vector2d(0.0, 0.0);
  const Eigen::VectorXd target = Eigen::Vector2d(1.0, 1.0);
  sut.step(1.0, p, target, 0.1);
  EXPECT_NEAR(p(0), 1.0 - std::exp(-0.1 / 0.5), 1e-15);
  EXPECT_EQ(p(1), 0.0);
  sut.step(2.0, p, target, 0.1);  // window over: X moves, a = exp(-0.4)
  EXPECT_NEAR(p(1), 1.0 - std::exp(-0.1 / 0.25), 1e-15);
}

TEST(DriveFaults, SlowDriveTravelLimitAndDriveFaultByHand) {
  Fault slow = axis(FaultKind::kDriveSlow, 0);
  slow.set(Param::kFactor, 4.0);
  Fault travel = axis(FaultKind::kTravelReduced, 1);
  travel.set(Param::kAmount, 0.5);
  Fault drive_fault = fault(FaultKind::kDriveFault, TargetClass::kDrive, -1, 3.0, 4.0);
  DriveFaultInjector sut({slow, travel, drive_fault}, Eigen::Vector2d(0.5, 0.5));
  Eigen::VectorXd p = Eigen::Vector2d(0.0, 0.0);
  sut.step(1.5, p, Eigen::Vector2d(2.0, 2.0), 0.2);
  EXPECT_NEAR(p(0), 2.0 * (1.0 - std::exp(-0.2 / 2.0)), 1e-15);  // T = 0.5 x 4
  EXPECT_NEAR(p(1), 0.5 * (1.0 - std::exp(-0.2 / 0.5)), 1e-15);  // goal clamped to 0.5
  const Eigen::VectorXd held = p;
  sut.step(3.5, p, Eigen::Vector2d(2.0, 2.0), 0.2);
  EXPECT_EQ(p, held);
  EXPECT_NE(sut.drive_fault(3.5).find("drive-fault"), std::string::npos);
  EXPECT_EQ(sut.drive_fault(4.0), "");
  EXPECT_EQ(sut.acting(1.5), 2);
  EXPECT_EQ(sut.acting(0.5), 0);
}

TEST(DriveFaults, CommandsLostOnlyInTheWindowAndByFraction) {
  Fault all = fault(FaultKind::kCommandsLost, TargetClass::kDrive, -1, 1.0, 2.0);
  all.set(Param::kFraction, 1.0);
  DriveFaultInjector sut({all}, Eigen::Vector2d(0.5, 0.5));
  EXPECT_FALSE(sut.command_lost(0.99));
  EXPECT_TRUE(sut.command_lost(1.0));
  EXPECT_TRUE(sut.command_lost(1.99));
  EXPECT_FALSE(sut.command_lost(2.0));
  Fault some = all;
  some.set(Param::kFraction, 0.25);
  some.seed = 11;
  DriveFaultInjector quarter({some}, Eigen::Vector2d(0.5, 0.5));
  int lost = 0;
  for (int k = 0; k < 8000; ++k) lost += quarter.command_lost(1.5) ? 1 : 0;
  EXPECT_NEAR(lost, 2000, 155);  // 4 standard deviations: 4 x sqrt(8000 x 0.25 x 0.75)
}

TEST(FaultClockTest, FollowsThePlayersClockAtItsSpeed) {
  FaultClock sut;
  EXPECT_TRUE(std::isinf(sut.at(0)));
  sut.anchor(10.0, 5.0, 1'000'000'000);
  EXPECT_DOUBLE_EQ(sut.at(1'000'000'000), 10.0);
  EXPECT_DOUBLE_EQ(sut.at(1'500'000'000), 12.5);
}

// ------------------------------------------------------------- the batch simulator

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The paper-fast profile (T = 0.01 s, time constants 0.04 s) and scenario
// (10 w1 on [2, 4) s) with `faults`.
struct FastRun {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> u, p;
  std::vector<bool> stepped, holding;
};
FastRun run_fast(const std::string& faults) {
  const auto profile = config::load_profile("nobeyama45m-paper-fast");
  const auto scenario = config::parse_scenario(
      read_file(std::string(MAO_SOURCE_DIR) + "/deploy/scenarios/paper-fast.toml") + "\n" + faults, "fast.toml", profile);
  sim::BatchSimulator sut(profile, scenario, profile.sample_interval_s);
  FastRun r;
  while (!sut.done()) {
    const auto& s = sut.advance();
    if (s.t_s > 6.0) break;
    r.t.push_back(s.t_s);
    r.u.push_back(s.control->u);
    r.p.push_back(s.p);
    r.stepped.push_back(s.controller_stepped);
    r.holding.push_back(s.holding);
  }
  return r;
}

std::size_t index_at(const FastRun& r, double t) {
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    if (r.t[k] >= t - 1e-9) return k;
  }
  return r.t.size() - 1;
}

TEST(BatchFaults, ASilentSensorHoldsTheCommandAndTheLoopResumesWithoutAJump) {
  const FastRun clean = run_fast("");
  const FastRun sut = run_fast(R"(
[[fault]]
kind = "sensor-silent"
start_s = 2.5
end_s = 2.6
)");
  const std::size_t a = index_at(sut, 2.5), b = index_at(sut, 2.6);
  // Before the fault both runs are the same.
  EXPECT_LT((sut.u[a - 1] - clean.u[a - 1]).norm(), 1e-12);
  // In the window: no step, the last command kept exactly, holding after the 1.5 T deadline.
  for (std::size_t k = a; k < b; ++k) {
    EXPECT_FALSE(sut.stepped[k]) << sut.t[k];
    EXPECT_EQ(sut.u[k], sut.u[a - 1]) << sut.t[k];
  }
  EXPECT_TRUE(sut.holding[a + 1]);
  // The first sample after it: the loop resumes (not held) without integrating
  // the gap: its command differs from the held one by the proportional and
  // one step's integral part only, well under the step from 0 to 10 w1.
  EXPECT_TRUE(sut.stepped[b]);
  EXPECT_FALSE(sut.holding[b]);
  EXPECT_LT((sut.u[b] - sut.u[b - 1]).norm(), 0.5);
  // And converges to the same steady state as the clean run by 3.9 s (10 w1: u = [-2.526, -0.613]).
  const std::size_t end = index_at(sut, 3.9);
  EXPECT_NEAR(sut.u[end](0), -2.526, 2e-3);
  EXPECT_NEAR(sut.u[end](1), -0.613, 2e-3);
  EXPECT_LT((sut.u[end] - clean.u[end]).norm(), 2e-3);
}

TEST(BatchFaults, OneDroppedSampleIsAHeldStepAsTheControllersWatchdogMakesIt) {
  const FastRun sut = run_fast(R"(
[[fault]]
kind = "samples-dropped"
start_s = 2.495
end_s = 2.505
fraction = 1.0
)");
  const std::size_t k = index_at(sut, 2.5);
  EXPECT_FALSE(sut.stepped[k]);
  EXPECT_EQ(sut.u[k], sut.u[k - 1]);
  // The next sample comes 2 T after the last: later than the 1.5 T deadline,
  // so the controller held first and this step did not integrate.
  EXPECT_TRUE(sut.stepped[k + 1]);
  EXPECT_FALSE(sut.holding[k + 1]);
}

TEST(BatchFaults, AStalledAxisStaysWhereItWasAndTheOtherMoves) {
  const FastRun sut = run_fast(R"(
[[fault]]
kind = "axis-stalled"
target = "axis:X"
start_s = 2.0
end_s = 3.0
)");
  const std::size_t a = index_at(sut, 2.0), b = index_at(sut, 3.0);
  // p at t_k is the position after the step from t_{k-1}: the stall acts on the steps from 2.0.
  for (std::size_t k = a + 1; k <= b; ++k) EXPECT_EQ(sut.p[k](1), sut.p[a](1)) << sut.t[k];
  EXPECT_GT(std::abs(sut.p[b](0) - sut.p[a](0)), 1.0);  // Z follows 10 w1 (to -2.5)
  EXPECT_GT(std::abs(sut.p[b + 20](1) - sut.p[b](1)), 1e-3);  // X moves again after
}

TEST(BatchFaults, AFeedDropoutAtConstantDisturbanceMovesNothing) {
  const FastRun clean = run_fast("");
  const FastRun sut = run_fast(R"(
[[fault]]
kind = "feed-invalid"
target = "radiator:r2"
start_s = 3.0
end_s = 3.5
)");
  // At 10 w1, settled by 3 s, leaving r2 out moves u by < 1e-6 (bumpless degraded mode).
  for (std::size_t k = index_at(sut, 3.0); k < index_at(sut, 3.5); ++k) {
    EXPECT_LT((sut.u[k] - clean.u[k]).norm(), 1e-5) << sut.t[k];
  }
}

TEST(BatchFaults, TheSameSeedGivesTheSameRun) {
  const char* faults = R"(
[[fault]]
kind = "feed-noise"
target = "radiator:*"
start_s = 2.2
end_s = 3.0
sigma = 0.3
seed = 5

[[fault]]
kind = "samples-dropped"
start_s = 2.0
end_s = 3.0
fraction = 0.3
seed = 9
)";
  const FastRun a = run_fast(faults), b = run_fast(faults);
  ASSERT_EQ(a.u.size(), b.u.size());
  for (std::size_t k = 0; k < a.u.size(); ++k) ASSERT_EQ(a.u[k], b.u[k]) << a.t[k];
  const FastRun clean = run_fast("");
  EXPECT_GT((a.u[index_at(a, 2.9)] - clean.u[index_at(a, 2.9)]).norm(), 1e-4);
}

}  // namespace
}  // namespace mao::scenario

// ------------------------------------------------------------ the emulators' faults

namespace mao::scenario {
namespace {

TEST(CosmosFaults, ConditionsInTheirWindowsCombine) {
  Fault drop = fault(FaultKind::kCosmosDrop, TargetClass::kCosmos, -1, 1.0, 2.0);
  Fault late = fault(FaultKind::kCosmosLate, TargetClass::kCosmos, -1, 1.5, 3.0);
  late.set(Param::kDelayS, 0.25);
  Fault refuse = fault(FaultKind::kCosmosRefuse, TargetClass::kCosmos, -1, 2.5, 3.5);
  const std::vector<Fault> faults{drop, late, refuse, feed(FaultKind::kFeedBias, 0, 0.0, 10.0)};
  EXPECT_FALSE(cosmos_conditions(faults, 0.5).any());
  const auto at_1_7 = cosmos_conditions(faults, 1.7);
  EXPECT_TRUE(at_1_7.drop);
  EXPECT_EQ(at_1_7.late_s, 0.25);
  EXPECT_FALSE(at_1_7.refuse);
  const auto at_2_7 = cosmos_conditions(faults, 2.7);
  EXPECT_FALSE(at_2_7.drop);
  EXPECT_TRUE(at_2_7.refuse);
  EXPECT_FALSE(at_2_7.garbage || at_2_7.disconnect);
  EXPECT_FALSE(cosmos_conditions(faults, 3.5).any());
}

Fault correlator(FaultKind kind, double start = 1.0, double end = 2.0) {
  return fault(kind, TargetClass::kCorrelator, -1, start, end);
}

TEST(CorrelatorFaults, SpectrumFaultsInTheirWindowsAndTheGlitchOnce) {
  Fault snr = correlator(FaultKind::kSnrDrop);
  snr.set(Param::kFactor, 3.0);
  Fault slip = correlator(FaultKind::kSwitchSlip, 1.5, 2.5);
  slip.set(Param::kCount, 2.0);
  Fault glitch = correlator(FaultKind::kTimeGlitch, 1.2);
  glitch.set(Param::kOffsetS, 1000.0);
  CorrelatorFaultInjector sut({snr, slip, glitch, correlator(FaultKind::kStreamGap, 3.0, 3.1)});
  EXPECT_EQ(sut.spectrum(0.9).faults_acting, 0);
  EXPECT_EQ(sut.spectrum(1.1).snr, 3.0);
  EXPECT_TRUE(sut.spectrum(1.2).glitch);
  EXPECT_EQ(sut.spectrum(1.2).glitch_offset_s, 0.0);  // once
  EXPECT_FALSE(sut.spectrum(1.3).glitch);
  EXPECT_EQ(sut.spectrum(1.6).slip_steps, 2);
  EXPECT_EQ(sut.spectrum(2.2).snr, 0.0);
  EXPECT_TRUE(sut.spectrum(3.05).gap);
  EXPECT_FALSE(sut.spectrum(3.1).gap);
}

TEST(CorrelatorFaults, DatagramFaultsByFractionOnlyInTheirWindows) {
  Fault loss = correlator(FaultKind::kDatagramLoss, 0.0, 10.0);
  loss.set(Param::kFraction, 0.2);
  loss.seed = 4;
  Fault truncate = correlator(FaultKind::kDatagramTruncate, 20.0, 30.0);
  truncate.set(Param::kFraction, 1.0);
  truncate.set(Param::kCount, 100.0);
  CorrelatorFaultInjector sut({loss, truncate});
  int lost = 0;
  for (int k = 0; k < 10000; ++k) lost += sut.datagram(5.0).drop ? 1 : 0;
  EXPECT_NEAR(lost, 2000, 160);  // 4 standard deviations
  EXPECT_FALSE(sut.datagram(15.0).drop);
  EXPECT_EQ(sut.datagram(15.0).truncate_to, 0u);
  EXPECT_EQ(sut.datagram(25.0).truncate_to, 100u);
  EXPECT_FALSE(sut.datagram(25.0).drop);
}

}  // namespace
}  // namespace mao::scenario
