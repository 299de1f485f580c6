// One writer per stream: take-over needs evidence, not a pause (issue 24,
// item 2), through the real services as processes on the loopback DDS
// configuration. A second writer is refused all along while the real one
// runs; the real one is then stopped (SIGSTOP) for 20 ms (2 T: more than the
// EPL deadline of 1.5 T) and for 50 ms, and continued. On main the second
// writer took the stream after 1.5 T (EPL) or 2 T (commands) of silence and
// the real one was then refused as the "second writer" for as long as the
// other wrote. Now the pause changes nothing: no take-over is logged, every
// refusal names the second writer only, and no sample of the second writer
// is ever used (its values are far from the loop's, so one used shows).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "../unit/test_profiles.hpp"
#include "loop_helpers.hpp"
#include "loop_writers.hpp"
#include "maoctl.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> args(int domain, const std::string& profile = "nobeyama45m-paper") {
  return {"--domain", std::to_string(domain), "--profile", profile, "--sample-interval", "0.01",
          "--enable", "--heartbeat", "0.2"};
}

std::string read_log(const fs::path& path) {
  std::ifstream in(path);
  return {(std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()};
}

// Every "second writer (incarnation X)" refusal in `log` names `expected`.
// Returns the first other incarnation refused, or "".
std::string other_refused(const std::string& log, const std::string& expected) {
  const std::string key = "a second writer (incarnation ";
  for (auto at = log.find(key); at != std::string::npos; at = log.find(key, at + 1)) {
    const std::string inc = log.substr(at + key.size(), 16);
    if (inc != expected) return inc;
  }
  return {};
}

bool all_heard(TestBus& bus, std::initializer_list<const char*> components) {
  return std::all_of(components.begin(), components.end(),
                     [&](const char* c) { return bus.latest_status(c) != nullptr; });
}

// The receiving service's log after the stalls: no take-over, the second
// writer (`second`, 16 hex digits) refused, and nobody else.
void expect_no_takeover(const fs::path& log_path, const std::string& second) {
  const std::string log = read_log(log_path);
  EXPECT_EQ(log.find("took over"), std::string::npos) << "a take-over after a pause; log " << log_path;
  EXPECT_NE(log.find("a second writer (incarnation " + second + ")"), std::string::npos)
      << "the second writer was not refused; log " << log_path;
  EXPECT_EQ(other_refused(log, second), "") << "the real writer was refused; log " << log_path;
}

// Stops `pid` for `pause_ms` while `tick` runs every 10 ms (the second
// writer's samples), from `before` ticks before to `after` ticks after.
template <class Tick>
void stall(TestBus& bus, pid_t pid, int pause_ms, int before, int after, Tick&& tick) {
  for (int k = 0; k < before; ++k) {
    tick();
    bus.poll_for(0.01);
  }
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(pause_ms);
  while (std::chrono::steady_clock::now() < until) {
    tick();
    bus.poll_for(0.005);
  }
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  for (int k = 0; k < after; ++k) {
    tick();
    bus.poll_for(0.01);
  }
}

TEST(TakeOver, AStalledSensorBridgeKeepsTheEplStreamAgainstASecondWriter) {
  use_loopback_dds();
  const int domain = 76;
  const auto logs = log_dir("takeover-epl");
  TestBus bus(domain);
  const auto a = args(domain, "nobeyama45m-paper-fast");
  ServiceProcess homology("mao-homology", a, logs / "homology.log");
  ServiceProcess actuator("mao-actuator", a, logs / "actuator.log");
  ServiceProcess controller("mao-controller", a, logs / "controller.log");
  ServiceProcess bridge("mao-sensor-bridge", a, logs / "sensor-bridge.log");
  ASSERT_TRUE(bus.poll_until([&] { return all_heard(bus, {"homology", "actuator", "controller", "sensor-bridge"}); }, 20.0));
  ServiceProcess player("mao-scenario-player", plus(a, {"--scenario", constant_w1_scenario(logs, 60.0).string()}),
                        logs / "player.log");
  // Converged: u = -M^+ 10 w1 = [-2.526, -0.613] (README, the paper's table).
  ASSERT_TRUE(bus.poll_until(
      [&] { return !bus.states.empty() && std::abs(bus.states.back().target_m[0] + 2.526) < 0.01; }, 30.0))
      << "did not converge; logs in " << logs;
  bus.poll_for(0.5);
  const double u_z = bus.states.back().target_m[0], u_x = bus.states.back().target_m[1];
  // The second writer: xi = [5, -5] mm exactly, far from the loop's.
  EplFeeder second(bus, 0xbbbb);
  second.without_homology();
  const Eigen::VectorXd y2 = paper_measurement_matrix() * Eigen::Vector2d(5e-3, -5e-3);
  const std::vector<bool> all(5, true);
  const auto forge = [&] { second.write_one(y2, all, 0); };
  bus.telemetry.clear();
  bus.states.clear();
  const pid_t pid = bridge.service_pid();
  ASSERT_GT(pid, 0);
  stall(bus, pid, 20, 50, 50, forge);   // 2 T: beyond the EPL deadline (1.5 T)
  stall(bus, pid, 50, 20, 100, forge);  // the reproduction: 50 ms
  expect_no_takeover(logs / "controller.log", "000000000000bbbb");
  std::size_t closed = 0;
  for (const auto& t : bus.telemetry) {
    EXPECT_FALSE(std::abs(t.xi_hat_m[0] - 5e-3) < 1e-9 && std::abs(t.xi_hat_m[1] + 5e-3) < 1e-9)
        << "a sample of the second writer was used (EPL " << t.epl_sequence << ")";
    closed += t.mode == mao_msg_MODE_CLOSED_LOOP;
  }
  EXPECT_GE(closed, 100U) << "the loop did not go on after the stalls; logs in " << logs;
  // u does not move: converged on a constant disturbance, the drive's target
  // stays within 0.01 (paper units: 0.4 % of u_bar) of where it was; on main
  // the second writer's samples drove it towards saturation.
  ASSERT_FALSE(bus.states.empty());
  double worst = 0.0;
  for (const auto& s : bus.states) {
    worst = std::max({worst, std::abs(s.target_m[0] - u_z), std::abs(s.target_m[1] - u_x)});
  }
  EXPECT_LT(worst, 0.01) << "the target moved during and after the stalls; logs in " << logs;
  ASSERT_FALSE(bus.telemetry.empty());
  EXPECT_EQ(bus.telemetry.back().mode, mao_msg_MODE_CLOSED_LOOP);
}

TEST(TakeOver, AStalledControllerKeepsTheCommandStreamAgainstASecondWriter) {
  use_loopback_dds();
  const int domain = 77;
  const auto logs = log_dir("takeover-command");
  TestBus bus(domain);
  ServiceProcess actuator("mao-actuator", args(domain), logs / "actuator.log");
  ServiceProcess controller("mao-controller", args(domain), logs / "controller.log");
  ASSERT_TRUE(bus.poll_until([&] { return all_heard(bus, {"actuator", "controller"}); }, 20.0));
  EplFeeder feed(bus);
  const Eigen::VectorXd y = paper_measurement_matrix() * Eigen::Vector2d(1e-3, 2e-3);
  const std::vector<bool> all(5, true);
  feed.publish(y, all, 50);
  // The second writer asks -40 mm on X: beyond anything the loop asks here.
  CommandWriter second(bus, 0xb2, std::chrono::milliseconds(15));
  bus.poll_for(0.5);  // discovery
  const auto tick = [&] {
    feed.write_one(y, all, 0);  // the controller keeps running (until stopped)
    second.write({-40e-3, 0.0});
  };
  bus.states.clear();
  const pid_t pid = controller.service_pid();
  ASSERT_GT(pid, 0);
  stall(bus, pid, 20, 50, 50, tick);   // 2 T: the actuator's command deadline
  stall(bus, pid, 50, 20, 100, tick);  // the reproduction: 50 ms
  expect_no_takeover(logs / "actuator.log", "00000000000000b2");
  ASSERT_FALSE(bus.states.empty());
  std::size_t following = 0;
  for (const auto& s : bus.states) {
    EXPECT_GT(s.target_m[0], -5e-3) << "the second writer's command was applied (state " << s.sequence_number << ")";
    following += !s.holding;
  }
  EXPECT_GE(following, 50U) << "the actuator did not follow the controller after the stalls; logs in " << logs;
  EXPECT_FALSE(bus.states.back().holding) << "the actuator holds: the real controller is refused; logs in " << logs;

  // The operator's path: maoctl accept-writer names the refused incarnation
  // (as the refusal does); from its next command the actuator follows it.
  const std::string dom = std::to_string(domain);
  {
    std::ostringstream out, err;
    const char* bad[] = {"maoctl", "--domain", dom.c_str(), "accept-writer", "actuator", "b2x"};
    EXPECT_NE(maoctl::run_maoctl(6, bad, out, err), 0);
    EXPECT_NE(err.str().find("incarnation"), std::string::npos) << err.str();
  }
  std::ostringstream out, err;
  const char* accept[] = {"maoctl", "--domain", dom.c_str(), "accept-writer", "actuator", "b2"};
  EXPECT_EQ(maoctl::run_maoctl(6, accept, out, err), 0) << out.str() << err.str();
  EXPECT_NE(out.str().find("writer 00000000000000b2 accepted"), std::string::npos) << out.str();
  for (int k = 0; k < 30; ++k) {
    tick();
    bus.poll_for(0.01);
  }
  EXPECT_NE(read_log(logs / "actuator.log").find("took over from"), std::string::npos) << "log in " << logs;
  EXPECT_NE(read_log(logs / "actuator.log").find("(accepted by an operator)"), std::string::npos) << "log in " << logs;
}

TEST(TakeOver, AKilledControllersSuccessorIsFollowedOnTheRostersEvidenceNotItsSilence) {
  // The take-over time is 30 s here: the new controller is followed within
  // seconds only because the old one's process is LOST by the roster's rule
  // (3 heartbeats, 0.6 s): the shell's evidence reaches the command gate.
  use_loopback_dds();
  const int domain = 78;
  const auto logs = log_dir("takeover-killed");
  TestBus bus(domain);
  ServiceProcess actuator("mao-actuator", plus(args(domain), {"--command-takeover", "30"}), logs / "actuator.log");
  auto controller = std::make_unique<ServiceProcess>("mao-controller", args(domain), logs / "controller-1.log");
  ASSERT_TRUE(bus.poll_until([&] { return all_heard(bus, {"actuator", "controller"}); }, 20.0));
  EplFeeder feed(bus);
  const Eigen::VectorXd y = paper_measurement_matrix() * Eigen::Vector2d(1e-3, 2e-3);
  const std::vector<bool> all(5, true);
  feed.publish(y, all, 50);
  ASSERT_FALSE(bus.states.empty());
  ASSERT_FALSE(bus.states.back().holding) << "the actuator does not follow the controller; logs in " << logs;
  const std::uint64_t old_sequence = bus.states.back().command_sequence;
  const pid_t pid = controller->service_pid();
  ASSERT_GT(pid, 0);
  ::kill(pid, SIGKILL);
  controller->stop();
  controller = std::make_unique<ServiceProcess>("mao-controller", args(domain), logs / "controller-2.log");
  bus.states.clear();
  bool followed = false;
  for (int k = 0; k < 1000 && !followed; ++k) {  // 10 s at most, far below 30 s
    feed.write_one(y, all, 0);
    bus.poll_for(0.01);
    followed = !bus.states.empty() && !bus.states.back().holding && bus.states.back().command_sequence < old_sequence;
  }
  EXPECT_TRUE(followed) << "the new controller was not followed; logs in " << logs;
  EXPECT_NE(read_log(logs / "actuator.log").find("(its process is gone: LOST or shut down)"), std::string::npos)
      << "log in " << logs;
}

}  // namespace
}  // namespace mao::testing
