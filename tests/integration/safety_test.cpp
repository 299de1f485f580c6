// Safety under faults (issue 9), through the real services as processes on
// the loopback DDS configuration: each test replays a case that stalled,
// jumped or misbehaved on main before the SampleGate, the writer
// incarnations and the bumpless start (README, "Safety").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include "../unit/test_profiles.hpp"
#include "loop_helpers.hpp"
#include "loop_writers.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kSecondNs = 1'000'000'000;

std::vector<std::string> args(int domain, const std::string& profile = "nobeyama45m-paper", double interval = 0.01) {
  return {"--domain", std::to_string(domain), "--profile", profile, "--sample-interval", std::to_string(interval),
          "--enable", "--heartbeat", "0.2"};
}

Eigen::VectorXd xi_m(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

bool detail_has(TestBus& bus, const std::string& component, const std::string& text, double timeout_s) {
  return bus.poll_until(
      [&] {
        const auto* s = bus.latest_status(component);
        return s != nullptr && std::string(s->detail).find(text) != std::string::npos;
      },
      timeout_s);
}

std::string detail_of(const TestBus& bus, const std::string& component) {
  const auto* s = bus.latest_status(component);
  return s == nullptr ? std::string("(no status)") : std::string(s->detail);
}

void wait_for(TestBus& bus, std::initializer_list<const char*> components) {
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (const char* c : components) {
          if (bus.latest_status(c) == nullptr) return false;
        }
        return true;
      },
      20.0));
}

// A controller and an actuator (simulated drive) on `domain`, the test's bus
// beside them, both reporting: the controller's first command needs the
// actuator's state.
struct ControllerAndActuator {
  ControllerAndActuator(int domain, const fs::path& logs)
      : bus(domain),
        controller("mao-controller", args(domain), logs / "controller.log"),
        actuator("mao-actuator", args(domain), logs / "actuator.log") {
    wait_for(bus, {"controller", "actuator"});
  }
  TestBus bus;
  ServiceProcess controller, actuator;
};

TEST(Safety, OneEplSampleFromTheFutureIsRefusedAndTheLoopGoesOn) {
  // On main: one sample stamped +1 day made every later sample "not newer"
  // until a restart; +3 s held the loop 3 s. Now each is refused, counted,
  // and the next real sample is used.
  use_loopback_dds();
  const auto logs = log_dir("safety-future-epl");
  ControllerAndActuator rig(71, logs);
  auto& bus = rig.bus;
  EplFeeder feed(bus);
  const Eigen::VectorXd y = paper_measurement_matrix() * xi_m(1e-3, 2e-3);
  const std::vector<bool> all(5, true);
  feed.publish(y, all, 30);
  const std::uint64_t day = feed.write_one(y, all, 86'400 * kSecondNs);
  feed.publish(y, all, 30);
  const std::uint64_t three_s = feed.write_one(y, all, 3 * kSecondNs);
  feed.publish(y, all, 30);
  const std::uint64_t last = feed.write_one(y, all, 0);
  bus.poll_for(0.2);

  std::size_t after_day = 0, after_three = 0;
  bool last_used = false;
  for (const auto& t : bus.telemetry) {
    EXPECT_NE(t.epl_sequence, day) << "the +1 day sample was used";
    EXPECT_NE(t.epl_sequence, three_s) << "the +3 s sample was used";
    if (t.mode != mao_msg_MODE_CLOSED_LOOP) continue;
    after_day += t.epl_sequence > day && t.epl_sequence < three_s;
    after_three += t.epl_sequence > three_s;
    last_used |= t.epl_sequence == last;
  }
  // 30 samples followed each (best effort on loopback: allow a few lost).
  EXPECT_GE(after_day, 20u) << "the loop stalled after the +1 day sample; log in " << logs;
  EXPECT_GE(after_three, 20u) << "the loop stalled after the +3 s sample; log in " << logs;
  EXPECT_TRUE(last_used);
  // (Samples the loaded machine delivered later than the deadline are refused as old too.)
  EXPECT_TRUE(detail_has(bus, "controller", "(future=2,", 2.0)) << detail_of(bus, "controller");
}

TEST(Safety, ASecondEplWriterIsRefusedAndReportedThenTakesOverWhenTheFirstFallsSilent) {
  // On main a second mao_epl writer on the same key was used interleaved
  // (u1 moved -2.526 -> -3.04), nothing reported. Now the first writer keeps
  // the stream, the second is refused and reported, and it takes over only
  // once the first is gone: here (the first has no status to be LOST by)
  // silent for the take-over time, 3 heartbeats = 0.6 s. (Issue 24: it was
  // the EPL deadline, 15 ms, and any pause handed the stream over.)
  use_loopback_dds();
  const auto logs = log_dir("safety-second-epl-writer");
  ControllerAndActuator rig(72, logs);
  auto& bus = rig.bus;
  EplFeeder first(bus, 0xaaaa), second(bus, 0xbbbb);
  second.without_homology();
  const Eigen::VectorXd y1 = paper_measurement_matrix() * xi_m(1e-3, 2e-3);
  const Eigen::VectorXd y2 = paper_measurement_matrix() * xi_m(5e-3, -5e-3);
  const std::vector<bool> all(5, true);
  first.publish(y1, all, 20);
  for (int k = 0; k < 40; ++k) {
    first.write_one(y1, all, 0);
    second.write_one(y2, all, 0);
    bus.poll_for(0.01);
  }
  std::size_t closed = 0;
  for (const auto& t : bus.telemetry) {
    if (t.mode != mao_msg_MODE_CLOSED_LOOP) continue;
    ++closed;
    // y1 = M [1, 2] mm exactly, so xi_hat is exactly that (rounding only).
    EXPECT_NEAR(t.xi_hat_m[0], 1e-3, 1e-12) << "a sample of the second writer was used";
    EXPECT_NEAR(t.xi_hat_m[1], 2e-3, 1e-12);
  }
  EXPECT_GE(closed, 40u);
  EXPECT_TRUE(detail_has(bus, "controller", "second_epl_writer=", 2.0)) << detail_of(bus, "controller");
  const std::string d = detail_of(bus, "controller");
  EXPECT_NE(d.find("second_writer="), std::string::npos) << d;

  // The first falls silent: for 0.3 s (half the take-over time) the second
  // is still refused; then it takes over.
  bus.telemetry.clear();
  second.publish(y2, all, 30);
  for (const auto& t : bus.telemetry) {
    EXPECT_NE(t.xi_hat_m[0], 5e-3) << "the second writer took over before the take-over time";
  }
  bus.telemetry.clear();
  second.publish(y2, all, 60);
  ASSERT_FALSE(bus.telemetry.empty());
  const auto& t = bus.telemetry.back();
  EXPECT_EQ(t.mode, mao_msg_MODE_CLOSED_LOOP);
  EXPECT_NEAR(t.xi_hat_m[0], 5e-3, 1e-12);
  EXPECT_NEAR(t.xi_hat_m[1], -5e-3, 1e-12);
  EXPECT_TRUE(bus.poll_until(
      [&] {
        std::ifstream in(logs / "controller.log");
        const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        return log.find("writer 000000000000bbbb took over from 000000000000aaaa (silent for more than the "
                        "take-over time 0.6") != std::string::npos;
      },
      2.0));
}

TEST(Safety, ASecondControllerIsRefusedByTheActuatorAndACommandFromTheFutureChangesNothing) {
  // Two command writers interleaved at 100 Hz asking +1 and -1 mm: the
  // actuator follows the first only and says a second controller is live;
  // one command stamped +1 h is refused; when the first falls silent for the
  // take-over time (3 heartbeats = 0.6 s; issue 24: it was 2 T) the second
  // takes over, not before.
  use_loopback_dds();
  const int domain = 73;
  const auto logs = log_dir("safety-second-controller");
  TestBus bus(domain);
  ServiceProcess actuator("mao-actuator", plus(args(domain), {"--drive-rate", "1000", "--state-rate", "500"}),
                          logs / "actuator.log");
  wait_for(bus, {"actuator"});
  const auto deadline = std::chrono::milliseconds(15);  // the controller's offered 1.5 T
  CommandWriter a(bus, 0xa1, deadline), b(bus, 0xb2, deadline);
  bus.poll_for(0.5);  // discovery
  for (int k = 0; k < 10; ++k) {  // a is the first controller the actuator hears
    a.write({1e-3, 0.0});
    bus.poll_for(0.01);
  }
  for (int k = 0; k < 60; ++k) {
    a.write({1e-3, 0.0});
    b.write({-1e-3, 0.0});
    if (k == 30) a.write({40e-3, 0.0}, 3600 * kSecondNs);
    bus.poll_for(0.01);
  }
  ASSERT_FALSE(bus.states.empty());
  for (const auto& s : bus.states) {
    EXPECT_GE(s.target_m[0], 0.0) << "a command of the second controller was applied";
    EXPECT_LE(s.target_m[0], 1e-3 + 1e-12) << "the command from the future was applied";
  }
  // While commands come (not holding), the target is exactly the first's.
  const auto following = [&] {
    for (auto it = bus.states.rbegin(); it != bus.states.rend(); ++it) {
      if (!it->holding) return it->target_m[0];
    }
    return std::nan("");
  };
  EXPECT_NEAR(following(), 1e-3, 1e-12);
  EXPECT_TRUE(detail_has(bus, "actuator", "second_controller=live", 2.0)) << detail_of(bus, "actuator");
  EXPECT_NE(detail_of(bus, "actuator").find("future=1,"), std::string::npos) << detail_of(bus, "actuator");

  bus.states.clear();
  for (int k = 0; k < 30; ++k) {  // 0.3 s: still refused
    b.write({-1e-3, 0.0});
    bus.poll_for(0.01);
  }
  for (const auto& s : bus.states) EXPECT_GE(s.target_m[0], 0.0) << "taken over before the take-over time";
  bus.states.clear();
  for (int k = 0; k < 60; ++k) {
    b.write({-1e-3, 0.0});
    bus.poll_for(0.01);
  }
  ASSERT_FALSE(bus.states.empty());
  EXPECT_NEAR(following(), -1e-3, 1e-12) << "the second controller did not take over";
}

TEST(Safety, DroppingFeedsDoesNotMoveTheControllersEstimate) {
  // y = M [1, 2] mm + (I - Pi) 1e-3 w1: an insuppressible part of norm
  // 0.33 mm. With every feed xi_hat = [1, 2] mm; on main, dropping feed r2
  // moved it by M_S^+ (I - Pi) w (computed below by QR, the naive estimate).
  // Now it stays within 1e-9 m, for one feed dropped and for two.
  use_loopback_dds();
  const auto logs = log_dir("safety-degraded");
  ControllerAndActuator rig(75, logs);
  auto& bus = rig.bus;
  EplFeeder feed(bus);
  const Eigen::MatrixXd m = paper_measurement_matrix();
  const Eigen::MatrixXd pi = m * (m.transpose() * m).inverse() * m.transpose();
  const Eigen::VectorXd insuppressible = (Eigen::MatrixXd::Identity(5, 5) - pi) * paper_w1() * 1e-3;
  const Eigen::VectorXd y = m * xi_m(1e-3, 2e-3) + insuppressible;
  feed.publish(y, {true, true, true, true, true}, 30);
  // The naive estimate without r2 (rows 0, 2, 3, 4), by QR: how far main moved.
  Eigen::MatrixXd sub(4, 2);
  Eigen::VectorXd ys(4);
  for (int j = 0, k = 0; j < 5; ++j) {
    if (j == 1) continue;
    sub.row(k) = m.row(j);
    ys(k++) = y(j);
  }
  const Eigen::VectorXd naive = sub.householderQr().solve(ys);
  ASSERT_GT((naive - xi_m(1e-3, 2e-3)).norm(), 1e-5);  // the case is one that moved on main
  for (const auto& valid : std::vector<std::vector<bool>>{{true, false, true, true, true}, {true, false, true, false, true}}) {
    bus.telemetry.clear();
    feed.publish(y, valid, 30);
    ASSERT_FALSE(bus.telemetry.empty());
    std::size_t closed = 0;
    for (const auto& t : bus.telemetry) {
      if (t.mode != mao_msg_MODE_CLOSED_LOOP) continue;
      ++closed;
      EXPECT_NEAR(t.xi_hat_m[0], 1e-3, 1e-9);
      EXPECT_NEAR(t.xi_hat_m[1], 2e-3, 1e-9);
    }
    EXPECT_GE(closed, 20u);
  }
}

TEST(Safety, ARestartedControllerStartsFromTheDriveAndIsNotLockedOut) {
  // On main: after kill -9 of the controller and a restart, the actuator
  // refused the new controller for 14.6 s (sequence numbers from 1 again),
  // then the target jumped from -2.5264 to 0.0. Now the new incarnation is
  // taken over after the old one's silence (2 T) and its first command is
  // the drive's target (AwpiController::track): no jump.
  use_loopback_dds();
  const int domain = 74;
  const auto logs = log_dir("safety-controller-restart");
  const std::string profile = "nobeyama45m-paper-fast";
  TestBus bus(domain);
  const auto a = args(domain, profile, 0.01);
  ServiceProcess homology("mao-homology", a, logs / "homology.log");
  ServiceProcess actuator("mao-actuator", plus(a, {"--drive-rate", "1000", "--state-rate", "250"}),
                          logs / "actuator.log");
  auto controller = std::make_unique<ServiceProcess>("mao-controller", a, logs / "controller-1.log");
  ServiceProcess bridge("mao-sensor-bridge", a, logs / "sensor-bridge.log");
  wait_for(bus, {"homology", "actuator", "controller", "sensor-bridge"});
  ServiceProcess player("mao-scenario-player",
                        plus(a, {"--scenario", constant_w1_scenario(logs, 60.0).string()}), logs / "player.log");
  // Converged: u = -M^+ 10 w1 = [-2.526, -0.613] (README, the paper's table).
  ASSERT_TRUE(bus.poll_until(
      [&] { return !bus.states.empty() && std::abs(bus.states.back().target_m[0] + 2.526) < 0.01; }, 20.0))
      << "did not converge; logs in " << logs;
  bus.poll_for(0.5);
  const pid_t pid = controller->service_pid();
  ASSERT_GT(pid, 0);
  ::kill(pid, SIGKILL);
  controller->stop();
  bus.poll_for(0.3);  // the actuator holds (2 T)
  ASSERT_FALSE(bus.states.empty());
  const double held_z = bus.states.back().target_m[0], held_x = bus.states.back().target_m[1];
  const std::uint64_t held_sequence = bus.states.back().command_sequence;
  EXPECT_TRUE(bus.states.back().holding);
  bus.states.clear();
  bus.telemetry.clear();
  controller = std::make_unique<ServiceProcess>("mao-controller", a, logs / "controller-2.log");

  // The new controller's commands are applied within 2 s of its start
  // (it needs discovery and the actuator's state first).
  ASSERT_TRUE(bus.poll_until(
      [&] {
        return !bus.states.empty() && !bus.states.back().holding && bus.states.back().command_sequence < held_sequence;
      },
      10.0))
      << "the restarted controller was locked out; logs in " << logs;
  bus.poll_for(1.0);
  // No jump: from the held target, every state moves by less than the loop
  // does per 4 ms at steady state (bound 1e-3, paper units); measured on
  // main: 2.526 in one command.
  double prev_z = held_z, prev_x = held_x, jump = 0.0;
  for (const auto& s : bus.states) {
    jump = std::max({jump, std::abs(s.target_m[0] - prev_z), std::abs(s.target_m[1] - prev_x)});
    prev_z = s.target_m[0];
    prev_x = s.target_m[1];
  }
  EXPECT_LT(jump, 1e-3) << "held at [" << held_z << ", " << held_x << "]; logs in " << logs;
  EXPECT_NEAR(bus.states.back().target_m[0], -2.526, 0.01);
  EXPECT_NEAR(bus.states.back().target_m[1], -0.613, 0.01);
}

}  // namespace
}  // namespace mao::testing
