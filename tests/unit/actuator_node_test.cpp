// ActuatorNode (common/node): mao-actuator's logic over the real simulated
// drive (node::SimulatedDrive, the exact first-order model), driven with a
// scripted clock, no DDS. Expected targets are worked out by hand from the
// limits (travel 1, step_max 0.1, slew 0.5 per s, step_min 0), positions
// from the exact first-order response p(t) = target (1 - exp(-t / 0.2)).
// Tolerance 1e-12 unless stated.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include "node/actuator_node.hpp"
#include "node_test_support.hpp"
#include "test_profiles.hpp"

namespace mao::testing {
namespace {

using node::CommandVerdict;
constexpr std::uint64_t kController = 9;

control::TelescopeProfile limited_profile() {
  auto p = paper_profile();
  p.sample_interval_s = 0.01;  // command deadline 2 x 0.01 = 20 ms
  p.travel_limit = Eigen::VectorXd::Constant(2, 1.0);
  p.step_max = Eigen::VectorXd::Constant(2, 0.1);
  p.slew_limit_per_s = Eigen::VectorXd::Constant(2, 0.5);
  return p;
}

class ActuatorNodeTest : public ::testing::Test {
 protected:
  void make(node::ActuatorSettings settings = {}) {
    drive = std::make_unique<node::SimulatedDrive>(Eigen::VectorXd::Constant(2, 0.2));
    sut = std::make_unique<node::ActuatorNode>(limited_profile(), settings, 0.05, 1.0, *drive, at(0.0), log,
                                               [this](const std::string& why) { reports.push_back(why); });
  }
  CommandVerdict command(double t, double u0, double u1, bool may_act = true) {
    const std::array<double, 2> u{u0, u1};
    return sut->on_command({{kController, ++sequence, host_ns(t)}, sequence, 2, u}, at(t), may_act);
  }
  Eigen::VectorXd target() const {
    node::ActuatorState s;
    sut->state(s);
    return s.target_m;
  }

  RecordingSink log;
  std::vector<std::string> reports;
  std::unique_ptr<node::SimulatedDrive> drive;
  std::unique_ptr<node::ActuatorNode> sut;
  std::uint64_t sequence = 0;
};

TEST_F(ActuatorNodeTest, TravelStepAndSlewLimitsBindEachCommand) {
  make();
  // t = 0, u = [5, 0.05]: axis 0 clamped to travel 1, then to one step 0.1
  // (no change before: the slew allowance is unbounded); axis 1 within.
  ASSERT_EQ(command(0.0, 5.0, 0.05), CommandVerdict::kApplied);
  EXPECT_NEAR(target()(0), 0.1, 1e-12);
  EXPECT_NEAR(target()(1), 0.05, 1e-12);
  EXPECT_TRUE(reports.size() == 1 && reports.back().empty()) << "a hold ending re-judges the input";
  // 10 ms later: the slew allowance 0.5 x 0.01 = 0.005 binds.
  command(0.01, 5.0, 0.05);
  EXPECT_NEAR(target()(0), 0.105, 1e-12);
  EXPECT_NEAR(target()(1), 0.05, 1e-12);
  // 1 s later, the other way: allowance 0.5 x 1 = 0.5 > step_max: 0.105 - 0.1.
  command(1.01, -5.0, 0.05);
  EXPECT_NEAR(target()(0), 0.005, 1e-12);
  const auto& c = sut->limit_counts();
  EXPECT_EQ(c.travel_clamped, 3u);
  EXPECT_EQ(c.step_clamped, 2u);
  EXPECT_EQ(c.slew_clamped, 1u);
  EXPECT_NE(sut->detail(host_ns(1.01)).find("travel_clamped=3 step_clamped=2 slew_clamped=1"), std::string::npos)
      << sut->detail(0);
}

TEST_F(ActuatorNodeTest, NoCommandWithinTheDeadlineHoldsWhereTheDriveIsAndSaysWhy) {
  make();
  command(0.0, 0.05, 0.0);
  sut->tick(at(0.01), true);
  EXPECT_FALSE(sut->holding());
  // 21 ms without a command (deadline 20 ms): hold at the drive's position.
  sut->tick(at(0.021), true);
  ASSERT_TRUE(sut->holding());
  EXPECT_EQ(reports.back(), "commands late: none for 21 ms (deadline 20 ms), holding position");
  const double p_hold = 0.05 * (1.0 - std::exp(-0.021 / 0.2));
  node::ActuatorState s;
  sut->state(s);
  EXPECT_NEAR(s.p_m(0), p_hold, 1e-12);
  EXPECT_NEAR(s.target_m(0), p_hold, 1e-12);
  EXPECT_TRUE(s.holding);
  // Holding: the drive stays there.
  sut->tick(at(0.2), true);
  sut->state(s);
  EXPECT_NEAR(s.p_m(0), p_hold, 1e-15);
  // Cyclone's deadline-missed holds too, with its own reason (when ENABLED).
  command(0.3, 0.05, 0.0);
  sut->hold("commands late: DDS deadline missed, holding position", true);
  EXPECT_EQ(reports.back(), "commands late: DDS deadline missed, holding position");
}

TEST_F(ActuatorNodeTest, ResumeAndReEnableStartFromTheHoldPointWithinOneStep) {
  make();
  command(0.0, 0.05, 0.0);
  sut->tick(at(0.021), true);  // holds at p_hold
  const double p_hold = 0.05 * (1.0 - std::exp(-0.021 / 0.2));
  // Resume at t = 0.3 asking 0.2: from p_hold by at most one step (the slew
  // allowance 0.5 x 0.3 = 0.15 > 0.1), not from the old target.
  command(0.3, 0.2, 0.0);
  EXPECT_FALSE(sut->holding());
  EXPECT_EQ(reports.back(), "") << "commands arrive again: no input trouble";
  EXPECT_NEAR(target()(0), p_hold + 0.1, 1e-12);
  // A tick at 0.31 moves the drive toward p_hold + 0.1; disabled then: it
  // holds where it is (not reported as trouble: not ENABLED). Enabled again
  // and commanded at 0.32: from there by the slew allowance
  // 0.5 x (0.32 - 0.3) = 0.01 (the time since the target last changed).
  sut->tick(at(0.31), true);
  const std::size_t reports_before = reports.size();
  sut->set_enabled(false, at(0.31));
  EXPECT_TRUE(sut->holding());
  EXPECT_EQ(reports.size(), reports_before);
  node::ActuatorState s;
  sut->state(s);
  const double p_disabled = p_hold + 0.1 * (1.0 - std::exp(-0.01 / 0.2));
  EXPECT_NEAR(s.p_m(0), p_disabled, 1e-12);
  EXPECT_NEAR(s.target_m(0), p_disabled, 1e-12);
  sut->set_enabled(true, at(0.315));
  command(0.32, 1.0, 0.0);
  EXPECT_NEAR(target()(0), p_disabled + 0.01, 1e-12);
}

TEST_F(ActuatorNodeTest, FutureOutOfOrderMisshapenAndUnauthorisedCommandsChangeNothing) {
  make();
  command(0.0, 0.05, 0.0);
  const Eigen::VectorXd before = target();
  // From the future by 0.1 s (skew bound 0.05 s).
  std::array<double, 2> u{0.09, 0.0};
  EXPECT_EQ(sut->on_command({{kController, 2, host_ns(0.11)}, 2, 2, u}, at(0.01), true), CommandVerdict::kRefusedGate);
  EXPECT_TRUE(log.has("command 2 refused: from the future by 0.100 s (clock skew bound 0.050 s)"));
  // Sequence 1 again.
  EXPECT_EQ(sut->on_command({{kController, 1, host_ns(0.012)}, 1, 2, u}, at(0.012), true), CommandVerdict::kRefusedGate);
  EXPECT_TRUE(log.has("command 1 refused: not newer than sequence 1 of the same writer"));
  // Three axes; a value not finite.
  EXPECT_EQ(sut->on_command({{kController, 2, host_ns(0.013)}, 2, 3, u}, at(0.013), true), CommandVerdict::kRefusedShape);
  u[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sut->on_command({{kController, 2, host_ns(0.014)}, 2, 2, u}, at(0.014), true), CommandVerdict::kRefusedShape);
  EXPECT_TRUE(log.has("command 2 refused: 2 axes (expected 2) or a value not finite"));
  // Not allowed to act (STANDBY, or another actuator live): ignored.
  sequence = 1;
  EXPECT_EQ(command(0.015, 0.09, 0.0, /*may_act=*/false), CommandVerdict::kIgnored);
  EXPECT_EQ(target(), before);
  EXPECT_NE(sut->detail(host_ns(0.015)).find("command_refused=2(future=1,old=0,not_newer=1,second_writer=0)"),
            std::string::npos)
      << sut->detail(0);
}

TEST_F(ActuatorNodeTest, TheStateIsPublishedEveryDriveOverStateTicksAndTheSimulatedDriveRefusesOperatorCommands) {
  node::ActuatorSettings s;
  s.drive_rate_hz = 1000.0;
  s.state_rate_hz = 250.0;
  make(s);
  int published = 0;
  for (int k = 1; k <= 12; ++k) published += sut->tick(at(0.001 * k), true) ? 1 : 0;
  EXPECT_EQ(published, 3);
  s.state_rate_hz = 2000.0;
  EXPECT_THROW(node::validated(s, limited_profile()), std::invalid_argument);
  EXPECT_EQ(sut->set_dry_run(std::array<double, 1>{1.0}).reason,
            "SET_DRY_RUN: the simulated first-order drive has no dry run");
  EXPECT_EQ(sut->confirm_offsets("op#1", std::array<double, 1>{0.0}).reason,
            "CONFIRM_OFFSETS: expected 2 values (the offsets in m, axes Z, X), then optionally 1 (force), got 1");
  EXPECT_EQ(sut->confirm_offsets("op#2", std::array<double, 2>{5.0, 0.0}).reason,
            "CONFIRM_OFFSETS: axis Z offset 5 m: beyond the travel limit 1 m");
  EXPECT_EQ(sut->confirm_offsets("op#3", std::array<double, 2>{0.0, 0.0}).reason,
            "CONFIRM_OFFSETS: the simulated first-order drive knows its own position: nothing to confirm");
}

// A drive without read-back that takes a confirmation (as COSMOS does),
// holding `held` by its own record (NaN: unknown).
class ConfirmableDrive final : public node::DriveBackend {
 public:
  explicit ConfirmableDrive(Eigen::VectorXd held) : target_(std::move(held)) {}
  void set_target(const Eigen::VectorXd&) override {}
  void advance(double) override {}
  const Eigen::VectorXd& position() const override { return target_; }
  const Eigen::VectorXd& target() const override { return target_; }
  const char* kind() const noexcept override { return "confirmable test drive"; }
  std::string confirm_offsets(const Eigen::VectorXd& offsets) override {
    target_ = offsets;
    return {};
  }

 private:
  Eigen::VectorXd target_;
};

// Issue 24 item 1: a confirmation beyond step_max (0.1 here, unit = m) from
// the offsets the drive holds needs the force flag (the value after the
// offsets); with unknown offsets there is nothing to compare. The reply
// names what was taken per axis in mm and m.
TEST(ActuatorNodeConfirm, BeyondStepMaxFromTheHeldOffsetsNeedsTheForceFlag) {
  RecordingSink log;
  ConfirmableDrive drive(Eigen::Vector2d(0.2, -0.3));
  node::ActuatorNode sut(limited_profile(), {}, 0.05, 1.0, drive, at(0.0), log, [](const std::string&) {});
  // Z differs by +0.15 (> 0.1), X by -0.05: refused naming Z only.
  EXPECT_EQ(sut.confirm_offsets("op#1", std::array<double, 2>{0.35, -0.35}).reason,
            "CONFIRM_OFFSETS: beyond step_max from the held offsets: Z +150.0000 mm (max 100.0000); needs force");
  EXPECT_EQ(drive.target(), Eigen::Vector2d(0.2, -0.3));
  // The flag 0 is no force; 2 is no flag.
  EXPECT_FALSE(sut.confirm_offsets("op#2", std::array<double, 3>{0.35, -0.35, 0.0}).ok);
  EXPECT_EQ(sut.confirm_offsets("op#3", std::array<double, 3>{0.35, -0.35, 2.0}).reason,
            "CONFIRM_OFFSETS: the force flag after the offsets must be 0 or 1, got 2.000000");
  // Within step_max on every axis (Z +0.05, X exactly -0.1): taken without force.
  const auto near = sut.confirm_offsets("op#4", std::array<double, 2>{0.25, -0.4});
  EXPECT_TRUE(near.ok) << near.reason;
  EXPECT_EQ(near.reason, "offsets confirmed: Z 250.0000 mm (0.25 m), X -400.0000 mm (-0.4 m)");
  // One step_max and a micrometre beyond: refused.
  EXPECT_FALSE(sut.confirm_offsets("op#6", std::array<double, 2>{0.25, -0.500001}).ok);
  // Forced: taken, and said so.
  const auto forced = sut.confirm_offsets("op#5", std::array<double, 3>{0.9, -0.9, 1.0});
  EXPECT_TRUE(forced.ok) << forced.reason;
  EXPECT_EQ(forced.reason, "offsets confirmed (forced): Z 900.0000 mm (0.9 m), X -900.0000 mm (-0.9 m)");
  EXPECT_EQ(drive.target(), Eigen::Vector2d(0.9, -0.9));
  // The same issuer and id again: the same answer, not done again.
  EXPECT_EQ(sut.confirm_offsets("op#5", std::array<double, 3>{0.0, 0.0, 1.0}).reason, forced.reason);
  EXPECT_EQ(drive.target(), Eigen::Vector2d(0.9, -0.9));

  // Unknown offsets (NaN): nothing to compare, taken as typed.
  ConfirmableDrive unknown(Eigen::Vector2d::Constant(std::nan("")));
  node::ActuatorNode fresh(limited_profile(), {}, 0.05, 1.0, unknown, at(0.0), log, [](const std::string&) {});
  EXPECT_TRUE(fresh.confirm_offsets("op#1", std::array<double, 2>{0.9, -0.9}).ok);
  // The status detail names the axes and their step_max in m.
  EXPECT_EQ(fresh.detail(0).rfind("axes=Z,X step_max_m=0.1,0.1 ", 0), 0u) << fresh.detail(0);
}

}  // namespace
}  // namespace mao::testing
