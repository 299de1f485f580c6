// ControllerNode (common/node): mao-controller's per-sample logic driven with
// a scripted clock, no DDS. Expected values are worked out by hand from the
// paper's M and gains (k_i = 1.57, k_p = 0.316) or by the core
// (control::AwpiController) stepped directly with the samples the node should
// use. Tolerances: 1e-12 (profile units ~1e-3: exact arithmetic up to
// rounding) unless stated.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include "node/controller_node.hpp"
#include "node_test_support.hpp"
#include "test_profiles.hpp"

namespace mao::testing {
namespace {

using node::ControllerMode;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kBridge = 42, kActuator = 7;

Eigen::VectorXd v2(double a, double b) { return (Eigen::VectorXd(2) << a, b).finished(); }

control::TelescopeProfile profile() {
  auto p = paper_profile();
  p.sample_interval_s = 0.01;  // EPL deadline 1.5 x 0.01 = 15 ms; --min-radiators 3 (m = 5 > n = 2)
  return p;
}

// One EPL sample as mao_msg_EplMeasurement carries it (fixed arrays).
// The service shell's evidence, by hand: `gone` is a writer whose process
// the roster has LOST (safety::WriterEvidence).
struct Gone final : safety::WriterEvidence {
  std::uint64_t gone_writer = 0;
  bool gone(std::uint64_t i, std::int64_t) const noexcept override { return i == gone_writer; }
  bool accepted(std::uint64_t, std::int64_t) const noexcept override { return false; }
};

struct Epl {
  std::uint64_t incarnation = kBridge, sequence = 0;
  std::int64_t source_ns = 0;
  int m = 5;
  std::array<double, 5> y{};
  std::array<bool, 5> valid{true, true, true, true, true};
  node::EplInput input() const { return {{incarnation, sequence, source_ns}, m, y, valid}; }
};

class ControllerNodeTest : public ::testing::Test {
 protected:
  // A node ENABLED at t = 0 with a homology correction g = 0 and the
  // actuator's target `target` (profile unit = m here: metres_per_unit 1).
  // The actuator's state may be 1 s old (100 T) unless given: the scripted
  // gaps below are longer than the default 5 T, which has its own test.
  void make(node::ControllerSettings settings = {}, double metres_per_unit = 1.0,
            control::TelescopeProfile p = profile()) {
    if (settings.actuator_state_max_age_s == 0.0) settings.actuator_state_max_age_s = 1.0;
    sut = std::make_unique<node::ControllerNode>(std::move(p), std::move(settings), 0.05, metres_per_unit, true,
                                                 at(0.0), log);
  }
  void homology(double t, std::array<double, 5> g = {}) {
    ASSERT_TRUE(sut->on_homology({{3, ++homology_seq, host_ns(t)}, 5, g}, at(t)));
  }
  void actuator(double t, Eigen::VectorXd target_m, std::uint64_t incarnation = kActuator) {
    std::array<double, 2> target{target_m(0), target_m(1)};
    sut->on_actuator_state({{incarnation, ++state_seq, host_ns(t)}, 2, target}, at(t));
  }
  // A fresh sample at t (source time = arrival time) with y = M xi.
  const node::ControllerOutput& epl(double t, const Eigen::VectorXd& values,
                                    std::array<bool, 5> valid = {true, true, true, true, true}, bool may_act = true) {
    Epl e;
    e.sequence = ++epl_seq;
    e.source_ns = host_ns(t);
    for (int i = 0; i < 5; ++i) e.y[static_cast<std::size_t>(i)] = valid[static_cast<std::size_t>(i)] ? values(i) : kNaN;
    e.valid = valid;
    return sut->on_epl(e.input(),
                       {.now = at(t), .may_act = may_act, .fault = false, .actuator_not_acting = not_acting});
  }
  // Why the actuator does not act, as the service's context says ("" = it acts).
  std::string not_acting;

  RecordingSink log;
  std::unique_ptr<node::ControllerNode> sut;
  std::uint64_t epl_seq = 0, homology_seq = 0, state_seq = 0;
  const Eigen::VectorXd y = paper_measurement_matrix() * v2(1e-3, 2e-3);  // xi = [1, 2] mm
};

TEST_F(ControllerNodeTest, LateEplHoldsSaysWhyAndResumesWithoutIntegratingTheGap) {
  make();
  homology(0.0);
  actuator(0.0, v2(0.0, 0.0));
  for (int k = 1; k <= 5; ++k) {
    ASSERT_EQ(epl(0.01 * k, y).mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  }
  const Eigen::VectorXd v_before = sut->core().last_result().v, u_before = sut->core().last_result().u;
  // Deadline 15 ms after the last accepted sample (t = 0.05), plus 0.1 ms.
  auto w = sut->watchdog(at(0.064), true, false);
  EXPECT_FALSE(w.late);
  EXPECT_EQ(w.next_steady_ns, at(0.05).steady_ns + 15'000'000 + 100'000);
  // A sample 0.1 s old arrives: older than deadline + skew (0.065 s), refused.
  Epl old;
  old.sequence = ++epl_seq;
  old.source_ns = host_ns(0.06 - 0.1);
  const auto& refused = sut->on_epl(old.input(), {.now = at(0.06), .may_act = true, .fault = false, .actuator_not_acting = {}});
  EXPECT_TRUE(refused.refused);
  EXPECT_FALSE(refused.accepted);
  w = sut->watchdog(at(0.066), true, false);
  ASSERT_TRUE(w.late);
  EXPECT_EQ(*w.late,
            "EPL samples late: none accepted for 16 ms (deadline 15 ms), integrator frozen, command held; last EPL "
            "sample 6 refused: too old: 0.100 s before this host's clock (bound 0.065 s)");
  EXPECT_TRUE(sut->core().holding());
  // Already reported late: no second report; the next look is coarse
  // (deadline / 3 = 5 ms).
  w = sut->watchdog(at(0.07), true, true);
  EXPECT_FALSE(w.late);
  EXPECT_EQ(w.next_steady_ns, at(0.07).steady_ns + 5'000'000);
  // A restarted bridge (new incarnation, sequence from 1; the old one LOST by
  // the roster, so taken over before the take-over time) 0.25 s later, with
  // y moved by M dp (the drive moved dp = [0.1, -0.05] mm during the gap):
  // v resumes exactly (hold froze it, the gap and the new writer's first
  // sample are not integrated), and u moves only by the proportional
  // response: du = -k_p dxi = -0.316 dp.
  const Eigen::VectorXd dp = v2(1e-4, -5e-5);
  Epl restarted;
  restarted.incarnation = kBridge + 1;
  restarted.sequence = 1;
  restarted.source_ns = host_ns(0.3);
  const Eigen::VectorXd y2 = y + paper_measurement_matrix() * dp;
  for (int i = 0; i < 5; ++i) restarted.y[static_cast<std::size_t>(i)] = y2(i);
  Gone evidence;
  sut->set_writer_evidence(&evidence);
  EXPECT_FALSE(sut->on_epl(restarted.input(), {.now = at(0.3), .may_act = true, .fault = false, .actuator_not_acting = {}}).accepted)
      << "a second writer while the first is not gone (take-over time 1.5 s)";
  evidence.gone_writer = kBridge;
  restarted.sequence = 2;
  restarted.source_ns = host_ns(0.3) + 1;
  const auto& r = sut->on_epl(restarted.input(), {.now = at(0.3), .may_act = true, .fault = false, .actuator_not_acting = {}});
  EXPECT_TRUE(r.accepted);
  ASSERT_EQ(r.mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  EXPECT_LT((r.v_m_times_s - v_before).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.u_m - (u_before - 0.316 * dp)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(log.has("EPL samples: writer 000000000000002b took over from 000000000000002a (its process is gone: LOST or shut down)"));
  // Cyclone's deadline-missed holds with its reason until the next sample.
  sut->deadline_missed();
  EXPECT_TRUE(sut->core().holding());
  EXPECT_EQ(sut->hold_reason(), "EPL deadline missed (DDS)");
}

TEST_F(ControllerNodeTest, AnInvalidRadiatorIsLeftOutAndAnUndeterminedSetHoldsNamingThem) {
  make();
  homology(0.0);
  actuator(0.0, v2(0.0, 0.0));
  EXPECT_EQ(epl(0.01, y).mode, ControllerMode::kClosedLoop);
  // r2 invalid (NaN): the other four rows determine xi = [1, 2] mm exactly.
  auto r = epl(0.02, y, {true, false, true, true, true});
  EXPECT_EQ(r.mode, ControllerMode::kClosedLoop);
  EXPECT_NEAR(r.xi_hat_m(0), 1e-3, 1e-12);
  EXPECT_NEAR(r.xi_hat_m(1), 2e-3, 1e-12);
  EXPECT_NE(sut->detail(host_ns(0.02)).find("radiators_used=10111"), std::string::npos) << sut->detail(0);
  // Only r3 and r5 ([1.607, 0] both: rank 1): hold, naming the invalid ones.
  r = epl(0.03, y, {false, false, true, false, true});
  EXPECT_EQ(r.mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "invalid radiators r1,r2,r4 leave an axis undetermined");
  EXPECT_NE(sut->detail(0).find("hold=\"invalid radiators r1,r2,r4 leave an axis undetermined\""), std::string::npos);
  // All valid again: closed loop.
  EXPECT_EQ(epl(0.04, y).mode, ControllerMode::kClosedLoop);
  EXPECT_EQ(sut->hold_reason(), "");
}

TEST_F(ControllerNodeTest, AFeedSetChangeKeepsXiHatForTheSameDisturbance) {
  // y = M xi + 1e-3 w1, w1 not in Image(M). With every radiator,
  // xi_hat = M^+ y; without r2 the core subtracts the remembered
  // insuppressible part r = (I - Pi) q_hat, so M_S^+ (q_hat - r) =
  // M_S^+ M M^+ y = M^+ y: xi_hat does not move (bumpless set change).
  make();
  homology(0.0);
  actuator(0.0, v2(0.0, 0.0));
  const Eigen::VectorXd yw = y + 1e-3 * paper_w1();
  const Eigen::VectorXd xi_full = paper_measurement_matrix().completeOrthogonalDecomposition().solve(yw);
  const Eigen::VectorXd xi1 = epl(0.01, yw).xi_hat_m;
  EXPECT_LT((xi1 - xi_full).cwiseAbs().maxCoeff(), 1e-12);
  const auto& r = epl(0.02, yw, {true, false, true, true, true});
  EXPECT_EQ(r.mode, ControllerMode::kClosedLoop);
  EXPECT_LT((r.xi_hat_m - xi_full).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(ControllerNodeTest, FewerValidRadiatorsThanMinRadiatorsHold) {
  node::ControllerSettings s;
  s.min_radiators = 4;
  make(s);
  homology(0.0);
  actuator(0.0, v2(0.0, 0.0));
  // r1, r3, r4 determine both axes, but 3 < 4.
  EXPECT_EQ(epl(0.01, y, {true, false, true, true, false}).mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "3 valid radiators, fewer than --min-radiators 4 (invalid: r2,r5)");
  s.min_radiators = 6;
  EXPECT_THROW(node::validated(s, profile()), std::invalid_argument);
}

TEST_F(ControllerNodeTest, NoOrAStaleHomologyCorrectionHolds) {
  make();
  actuator(0.0, v2(0.0, 0.0));
  EXPECT_EQ(epl(0.01, y).mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "no homology correction yet");
  // Refused corrections change nothing: wrong count, a non-finite value.
  EXPECT_FALSE(sut->on_homology({{3, 1, host_ns(0.0)}, 4, std::array<double, 5>{}}, at(0.0)));
  EXPECT_FALSE(sut->on_homology({{3, 2, host_ns(0.0005)}, 5, std::array<double, 5>{0, kNaN, 0, 0, 0}}, at(0.0005)));
  EXPECT_TRUE(log.has("homology correction with 4 radiators refused (profile has 5)"));
  EXPECT_TRUE(log.has("homology correction with a non-finite value refused"));
  homology_seq = 2;  // the gate took those two (order is judged before content)
  homology(0.001);
  // |t_EPL - t_homology| = 4.899 s <= 5 s: used; 5.199 s: stale.
  actuator(4.9, v2(0.0, 0.0));
  EXPECT_EQ(epl(4.9, y).mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  actuator(5.2, v2(0.0, 0.0));
  EXPECT_EQ(epl(5.2, y).mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "homology correction stale");
  // g is subtracted in the metres it came in: q_hat = y - g.
  homology(5.3, {1e-4, 0, 0, 0, 0});
  actuator(5.3, v2(0.0, 0.0));
  const auto& r = epl(5.3, y);
  EXPECT_NEAR(r.q_hat_m(0), y(0) - 1e-4, 1e-15);
  EXPECT_DOUBLE_EQ(r.g_m(0), 1e-4);
}

TEST_F(ControllerNodeTest, ScheduledEplOffsetsApplyFromTheirTimesOnTopOfTheOperators) {
  // Schedule: from t = 1 s r1 +0.5 mm, r5 -0.25 mm; from t = 3 s none. The
  // operator's offset r3 +0.1 mm is added throughout. y = 0, g = 0, so
  // q_hat = -offset. Profile in mm (metres_per_unit 1e-3): offsets enter in
  // metres and come back in metres.
  node::ControllerSettings s;
  Eigen::VectorXd first(5), none = Eigen::VectorXd::Zero(5);
  first << 0.5, 0, 0, 0, -0.25;  // profile unit (mm)
  s.offset_schedule = control::OffsetSchedule(5, {{host_ns(1.0), first}, {host_ns(3.0), none}});
  make(s, 1e-3);
  homology(0.0);
  const std::array<double, 5> op{0, 0, 1e-4, 0, 0};
  ASSERT_TRUE(sut->set_epl_offset(op).ok);
  EXPECT_FALSE(sut->set_epl_offset(std::array<double, 4>{}).ok);
  EXPECT_EQ(sut->set_epl_offset(std::array<double, 5>{0, kNaN, 0, 0, 0}).reason, "EPL offset entry 1 is not finite");
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(5);
  struct Case { double t, r1, r3, r5; };
  for (const Case c : {Case{0.5, 0, 1e-4, 0}, Case{0.999, 0, 1e-4, 0}, Case{1.0, 0.5e-3, 1e-4, -0.25e-3},
                       Case{2.999, 0.5e-3, 1e-4, -0.25e-3}, Case{3.0, 0, 1e-4, 0}}) {
    const auto& r = epl(c.t, zero, {true, true, true, true, true}, /*may_act=*/false);
    ASSERT_TRUE(r.publish) << c.t;
    EXPECT_EQ(r.mode, ControllerMode::kStandby);
    EXPECT_NEAR(r.epl_offset_m(0), c.r1, 1e-18) << c.t;
    EXPECT_NEAR(r.epl_offset_m(2), c.r3, 1e-18) << c.t;
    EXPECT_NEAR(r.epl_offset_m(4), c.r5, 1e-18) << c.t;
    EXPECT_NEAR(r.q_hat_m(0), -c.r1, 1e-18) << c.t;
    EXPECT_NEAR(r.q_hat_m(4), -c.r5, 1e-18) << c.t;
  }
}

TEST_F(ControllerNodeTest, FutureSamplesRegressionsAndASecondWriterAreRefusedAndChangeNothing) {
  make();
  homology(0.0);
  actuator(0.0, v2(0.0, 0.0));
  // The core stepped directly with the samples the node must use (t = 0.01,
  // 0.02, 0.03), aligned as the node aligns (track the actuator's target 0).
  control::AwpiController reference(profile().awpi_config());
  reference.track(v2(0.0, 0.0));
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(5);
  epl(0.01, y);
  reference.step(y, g, 0.0);
  epl(0.02, y);
  reference.step(y, g, 0.01);
  // From the future by 0.1 s (skew bound 0.05 s).
  Epl e;
  e.sequence = 3;
  e.source_ns = host_ns(0.125);
  for (int i = 0; i < 5; ++i) e.y[static_cast<std::size_t>(i)] = 1.0;
  EXPECT_TRUE(sut->on_epl(e.input(), {.now = at(0.025), .may_act = true, .fault = false, .actuator_not_acting = {}}).refused);
  EXPECT_TRUE(log.has("EPL sample 3 refused: from the future by 0.100 s (clock skew bound 0.050 s)"));
  // Sequence 2 again, and sequence 3 older than sequence 2.
  e.sequence = 2;
  e.source_ns = host_ns(0.026);
  EXPECT_TRUE(sut->on_epl(e.input(), {.now = at(0.026), .may_act = true, .fault = false, .actuator_not_acting = {}}).refused);
  e.sequence = 3;
  e.source_ns = host_ns(0.015);
  EXPECT_TRUE(sut->on_epl(e.input(), {.now = at(0.027), .may_act = true, .fault = false, .actuator_not_acting = {}}).refused);
  // (the first of a kind is logged at once, the next within 1 s counted)
  EXPECT_TRUE(log.has("EPL sample 2 refused: not newer than sequence 2 of the same writer"));
  // Another bridge while this one is live.
  e.incarnation = 43;
  e.sequence = 1;
  e.source_ns = host_ns(0.028);
  EXPECT_TRUE(sut->on_epl(e.input(), {.now = at(0.028), .may_act = true, .fault = false, .actuator_not_acting = {}}).refused);
  EXPECT_NE(sut->detail(host_ns(0.028)).find("epl_refused=4(future=1,old=0,not_newer=2,second_writer=1)"),
            std::string::npos)
      << sut->detail(0);
  EXPECT_NE(sut->detail(host_ns(0.028)).find("second_epl_writer="), std::string::npos);
  // The next good sample integrates from sample 2 as if nothing had come.
  epl_seq = 2;
  const auto& r = epl(0.03, y);
  const auto& ref = reference.step(y, g, 0.01);
  EXPECT_LT((r.v_m_times_s - ref.v).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((r.u_m - ref.u).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_DOUBLE_EQ(r.interval_s, 0.01);
}

TEST_F(ControllerNodeTest, StartEnableDryRunOffAndANewActuatorStartFromTheDrivesTarget) {
  // Profile in mm; targets and commands in metres. With y = 0 (xi_hat = 0)
  // the first command equals the actuator's target (track:
  // v = -K_i^-1 (u_now + K_p xi_hat), so u_tilde = u_now), saturated at
  // u_bar = 4 mm.
  make({}, 1e-3);
  homology(0.0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(5);
  EXPECT_EQ(epl(0.01, zero).mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "no actuator state yet: the first command must start from the drive's target");
  actuator(0.01, v2(0.3e-3, -0.2e-3));
  auto r = epl(0.02, zero);
  ASSERT_EQ(r.mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  EXPECT_NEAR(r.u_m(0), 0.3e-3, 1e-15);
  EXPECT_NEAR(r.u_m(1), -0.2e-3, 1e-15);
  EXPECT_TRUE(log.has("starting from the actuator's target"));
  // Disabled: STANDBY, no command; the drive is moved meanwhile; enabled
  // again: the first command is the drive's new target.
  sut->set_enabled(false, at(0.03));
  EXPECT_EQ(epl(0.03, zero, {true, true, true, true, true}, false).mode, ControllerMode::kStandby);
  actuator(0.04, v2(0.5e-3, 0.1e-3));
  sut->set_enabled(true, at(0.04));
  r = epl(0.05, zero);
  EXPECT_NEAR(r.u_m(0), 0.5e-3, 1e-15);
  EXPECT_NEAR(r.u_m(1), 0.1e-3, 1e-15);
  // Dry run: telemetry, no command; off again: start from the target.
  EXPECT_TRUE(sut->set_dry_run(std::array<double, 1>{1.0}).changed);
  EXPECT_EQ(epl(0.06, zero).mode, ControllerMode::kDryRun);
  actuator(0.06, v2(-1e-3, 0.0));
  sut->set_dry_run(std::array<double, 1>{0.0});
  r = epl(0.07, zero);
  EXPECT_NEAR(r.u_m(0), -1e-3, 1e-15);
  // A restarted actuator (new incarnation, once the old one is LOST) at
  // 5 mm: start from there, saturated at 4 mm.
  Gone evidence;
  evidence.gone_writer = kActuator;
  sut->set_writer_evidence(&evidence);
  actuator(1.2, v2(5e-3, 0.0), kActuator + 1);
  r = epl(1.2, zero);
  EXPECT_NEAR(r.u_m(0), 4e-3, 1e-15);
  EXPECT_EQ(r.saturation(0), 1);
  EXPECT_TRUE(log.has("a new actuator incarnation: the next command starts from its target"));
  // The actuator's state goes stale while running: hold until a fresh one.
  r = epl(2.3, zero);
  EXPECT_EQ(r.mode, ControllerMode::kHold);
  EXPECT_NE(sut->hold_reason().find("actuator state stale"), std::string::npos) << sut->hold_reason();
  // Reset is refused in closed loop.
  EXPECT_FALSE(sut->reset(true).ok);
  EXPECT_TRUE(sut->reset(false).ok);
}

TEST_F(ControllerNodeTest, WhileTheActuatorDoesNotActItHoldsAtTheDrivesTargetAndResumesFromIt) {
  // Issue 24 item 3: the actuator disabled under a disturbance the drive
  // does not correct (xi_hat = [1, 2] mm every sample). Held: mode HOLD, the
  // integrator set so that u = the drive's target every step (v = -K_i^-1
  // (u + K_p xi_hat), by hand), never saturated, nothing integrated; the
  // status says why. Acting again at a moved target: the first u is that
  // target exactly, then it integrates from there (du = -k_i h xi_hat).
  make();
  homology(0.0);
  actuator(0.0, v2(-2.5e-3, -0.6e-3));
  ASSERT_EQ(epl(0.01, y).mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  not_acting = "actuator STANDBY (disabled by the operator)";
  for (int k = 2; k <= 60; ++k) {
    const double t = 0.01 * k;
    actuator(t, v2(-2.5e-3, -0.6e-3));
    const auto& r = epl(t, y);
    ASSERT_EQ(r.mode, ControllerMode::kHold) << k;
    EXPECT_NEAR(r.u_m(0), -2.5e-3, 1e-15) << k;
    EXPECT_NEAR(r.u_m(1), -0.6e-3, 1e-15) << k;
    EXPECT_EQ(r.saturation, Eigen::Vector2i::Zero()) << k;
    EXPECT_NEAR(r.v_m_times_s(0), -(-2.5e-3 + 0.316 * 1e-3) / 1.57, 1e-15) << k;
    EXPECT_NEAR(r.v_m_times_s(1), -(-0.6e-3 + 0.316 * 2e-3) / 1.57, 1e-15) << k;
  }
  EXPECT_EQ(sut->hold_reason(), "actuator STANDBY (disabled by the operator)");
  EXPECT_TRUE(sut->held_for_actuator());
  EXPECT_NE(sut->detail(0).find("holding=1 hold=\"actuator STANDBY"), std::string::npos) << sut->detail(0);
  EXPECT_TRUE(log.has("holding for the actuator: actuator STANDBY (disabled by the operator)"));
  // Enabled again, the drive re-based at -2.4 mm.
  not_acting.clear();
  actuator(0.61, v2(-2.4e-3, -0.6e-3));
  auto r = epl(0.61, y);
  ASSERT_EQ(r.mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  EXPECT_NEAR(r.u_m(0), -2.4e-3, 1e-15);
  EXPECT_NEAR(r.u_m(1), -0.6e-3, 1e-15);
  r = epl(0.62, y);
  EXPECT_NEAR(r.u_m(0), -2.4e-3 - 1.57 * 0.01 * 1e-3, 1e-15);
  EXPECT_NEAR(r.u_m(1), -0.6e-3 - 1.57 * 0.01 * 2e-3, 1e-15);
  EXPECT_FALSE(sut->held_for_actuator());
}

TEST_F(ControllerNodeTest, AStaleActuatorStateHoldsWithinFivePeriodsAtTheLastTargetNotAWoundUpCommand) {
  // Issue 24 item 9: the drive's state stops (a partition of its host). With
  // the default bound 5 T = 50 ms the controller integrates at most until
  // then, and in HOLD shows the drive's last target, not its own command.
  node::ControllerSettings s;
  s.actuator_state_max_age_s = 0.0;  // default: 5 T
  sut = std::make_unique<node::ControllerNode>(profile(), s, 0.05, 1.0, true, at(0.0), log);
  homology(0.0);
  actuator(0.0, v2(-2.554e-3, 0.0));
  ASSERT_EQ(epl(0.01, y).mode, ControllerMode::kClosedLoop);
  EXPECT_EQ(epl(0.04, y).mode, ControllerMode::kClosedLoop);  // 40 ms old: within the bound
  const auto& r = epl(0.06, y);                                 // 60 ms: stale
  ASSERT_EQ(r.mode, ControllerMode::kHold);
  EXPECT_EQ(sut->hold_reason(), "actuator state stale (60 ms old, bound 50 ms): its commands may not arrive");
  EXPECT_NEAR(r.u_m(0), -2.554e-3, 1e-15);
  EXPECT_NEAR(r.u_m(1), 0.0, 1e-15);
  for (int k = 7; k < 200; ++k) EXPECT_NEAR(epl(0.01 * k, y).u_m(0), -2.554e-3, 1e-15);
  // The state comes back with the drive where it held: resume from there.
  actuator(2.0, v2(-2.554e-3, 0.0));
  const auto& back = epl(2.0, y);
  ASSERT_EQ(back.mode, ControllerMode::kClosedLoop) << sut->hold_reason();
  EXPECT_NEAR(back.u_m(0), -2.554e-3, 1e-15);
}

TEST(ActuatorNotActing, NamesWhyFromTheActuatorsStatus) {
  node::ActuatorStatusView a;
  EXPECT_EQ(node::actuator_not_acting(a), "actuator: no status from it yet (still listening before it enables)");
  a.heard = true;
  a.state = "STANDBY";
  EXPECT_EQ(node::actuator_not_acting(a), "actuator STANDBY");
  a.state = "FAULT";
  a.reason = "drive lost";
  EXPECT_EQ(node::actuator_not_acting(a), "actuator FAULT (drive lost)");
  a.enabled = true;
  EXPECT_EQ(node::actuator_not_acting(a), "");
  a.dry_run = true;
  EXPECT_EQ(node::actuator_not_acting(a), "actuator in dry run: nothing reaches the drive");
  a.lost = true;
  EXPECT_EQ(node::actuator_not_acting(a), "actuator LOST: its status stopped");
}

TEST_F(ControllerNodeTest, BadSettingsAndSampleShapesAreNamed) {
  node::ControllerSettings s;
  s.epl_deadline_s = -1.0;
  EXPECT_THROW(node::validated(s, profile()), std::invalid_argument);
  // The actuator state's age: 0 is 5 T; 2 T .. 100 T (T = 0.01 s) allowed.
  s = {};
  EXPECT_DOUBLE_EQ(node::validated(s, profile()).actuator_state_max_age_s, 0.05);
  for (const double bad : {-1.0, 0.019, 1.01, std::numeric_limits<double>::infinity(), kNaN}) {
    s.actuator_state_max_age_s = bad;
    try {
      node::validated(s, profile());
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--actuator-state-max-age"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be 0.02..1 s (2 to 100 loop periods of 0.01 s; 0: 5 periods)"),
                std::string::npos)
          << e.what();
    }
  }
  s.actuator_state_max_age_s = 0.02;
  EXPECT_DOUBLE_EQ(node::validated(s, profile()).actuator_state_max_age_s, 0.02);
  make();
  Epl e;
  e.m = 4;
  e.sequence = 1;
  e.source_ns = host_ns(0.01);
  EXPECT_TRUE(sut->on_epl(e.input(), {.now = at(0.01), .may_act = true, .fault = false, .actuator_not_acting = {}}).refused);
  EXPECT_TRUE(log.has("EPL sample 1 with 4 radiators refused (profile has 5)"));
  EXPECT_EQ(sut->set_gains(std::array<double, 3>{}).reason,
            "set gains needs 4 values (k_i per axis, then k_p per axis; k_a kept) or 6 (then k_a per axis), got 3");
}

}  // namespace
}  // namespace mao::testing
