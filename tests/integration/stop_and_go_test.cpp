// Stop-and-go of the actuator through the real services as processes on the
// loopback DDS configuration (issue 24, items 3 and 9; README, "Safety",
// "Stop and go"): while the actuator does not act - disabled, or its state
// stale - the controller holds at the drive's target (mode HOLD, u = the
// target, never saturated, nothing integrated), and when it acts again the
// loop resumes from the drive's target: no state moves by 1e-3 of its travel.
//
// The loop: the paper-fast profile at T = 10 ms, 10 w1 from t = 0.5 s, so it
// converges to u = -M^+ 10 w1 = [-2.526, -0.613] (README, the paper's table);
// while the actuator does not act a second 10 w1 is added for a while, which
// winds an integrator that does not hold up to the saturation limit 4 (on
// main: a jump of 3.39 in one step on re-enable, as the issue saw). It is gone
// again before the actuator acts, so a loop that held has nothing to move.
//
// Travel: the paper's drive has no travel limit; the command range is the
// saturation limit +-u_bar = +-4, 8 units, so 1e-3 of it is 8e-3 per state
// (the loop moves the drive by less than 1e-3 per state at steady state).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "config/profile_file.hpp"
#include "cosmos_emulator_process.hpp"
#include "loop_helpers.hpp"
#include "loop_writers.hpp"
#include "service/service_shell.hpp"
#include "service_process.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;
constexpr double kSaturation = 4.0;          // u_bar of nobeyama45m-paper-fast, both axes
constexpr double kStepBound = 1e-3 * 8.0;    // 1e-3 of the command range 2 u_bar
constexpr double kConvergedZ = -2.526, kConvergedX = -0.613;

std::vector<std::string> args(int domain) {
  return {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper-fast", "--sample-interval", "0.01",
          "--enable", "--heartbeat", "0.2"};
}

// 10 w1 from 0.5 s, and 10 w1 more on each [from, to) of `extra`.
using Windows = std::vector<std::pair<double, double>>;
fs::path winding_scenario(const fs::path& dir, const Windows& extra) {
  const fs::path path = dir / "winding-w1.toml";
  std::ofstream out(path);
  out << "name = \"winding-w1\"\nlength_unit = \"arbitrary\"\nduration_s = 60\nradiator_count = 5\n\n"
         "[directions]\nw1 = [0.435, 0.302, 0.302, 0.376, 0.698]\n\n"
         "[[disturbance]]\nkind = \"constant\"\nstart_s = 0.5\nend_s = 60\ndirection = \"w1\"\namplitude = 10.0\n\n";
  for (const auto& [from, to] : extra) {
    out << "[[disturbance]]\nkind = \"constant\"\nstart_s = " << from << "\nend_s = " << to
        << "\ndirection = \"w1\"\namplitude = 10.0\n\n";
  }
  out << "[elevation]\nconstant_deg = 45.0\n";
  return path;
}

// The five services of the loop, the player on the winding scenario; the
// controller also with `controller_args`.
struct Loop {
  Loop(int domain, const fs::path& logs, const Windows& extra, const std::vector<std::string>& controller_args = {})
      : bus(domain) {
    const auto a = args(domain);
    homology = std::make_unique<ServiceProcess>("mao-homology", a, logs / "homology.log");
    actuator = std::make_unique<ServiceProcess>("mao-actuator", plus(a, {"--drive-rate", "1000", "--state-rate", "250"}),
                                                logs / "actuator.log");
    controller = std::make_unique<ServiceProcess>("mao-controller", plus(a, controller_args), logs / "controller.log");
    bridge = std::make_unique<ServiceProcess>("mao-sensor-bridge", a, logs / "sensor-bridge.log");
    EXPECT_TRUE(loop_services_reported(bus, 20.0)) << logs;
    player = std::make_unique<ServiceProcess>(
        "mao-scenario-player", plus(a, {"--scenario", winding_scenario(logs, extra).string()}), logs / "player.log");
  }
  // Polls until the player's scenario time reaches t_s.
  bool scenario_reaches(double t_s, double timeout_s) {
    return bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s >= t_s; },
                          timeout_s);
  }
  bool converged() const {
    return !bus.states.empty() && std::abs(bus.states.back().target_m[0] - kConvergedZ) < 0.01 &&
           std::abs(bus.states.back().target_m[1] - kConvergedX) < 0.01;
  }
  // The loop converged to u = -M^+ 10 w1 before scenario time `before_s`.
  void converge(double before_s, const fs::path& logs) {
    ASSERT_TRUE(scenario_reaches(3.5, 30.0)) << logs;
    ASSERT_TRUE(bus.poll_until([&] { return converged(); }, 10.0)) << "did not converge; logs in " << logs;
    ASSERT_LT(bus.disturbances.back().scenario_time_s, before_s) << "converged too late for the case";
  }
  // Back in closed loop at u = -M^+ 10 w1.
  void expect_resumed() const {
    ASSERT_FALSE(bus.telemetry.empty());
    EXPECT_EQ(bus.telemetry.back().mode, mao_msg_MODE_CLOSED_LOOP) << controller_detail();
    EXPECT_FALSE(bus.states.back().holding);
    EXPECT_NEAR(bus.states.back().target_m[0], kConvergedZ, 0.01);
    EXPECT_NEAR(bus.states.back().target_m[1], kConvergedX, 0.01);
  }
  std::string controller_detail() const {
    const auto* s = bus.latest_status("controller");
    return s == nullptr ? std::string("(no status)") : text(s->detail, sizeof s->detail);
  }
  TestBus bus;
  std::unique_ptr<ServiceProcess> homology, actuator, controller, bridge, player;
  // Sends `kind` (with `values`) to `component` and expects COMPLETED.
  void command(const std::string& component, mao_msg_OperatorCommandKind kind, const std::vector<double>& values = {}) {
    const auto id = bus.send(component, kind, values);
    const auto* ack = bus.final_ack(id);
    ASSERT_NE(ack, nullptr) << component << " did not answer";
    ASSERT_EQ(ack->result, mao_msg_ACK_COMPLETED) << text(ack->reason, sizeof ack->reason);
  }
};

// The largest move of the drive's target or position between consecutive
// states from index `from` on, starting from `held` (its target then).
double largest_step(const std::vector<mao_msg_SubreflectorState>& states, std::size_t from,
                    const mao_msg_SubreflectorState& held) {
  double step = 0.0;
  const mao_msg_SubreflectorState* prev = &held;
  for (std::size_t k = from; k < states.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      step = std::max({step, std::abs(states[k].target_m[i] - prev->target_m[i]),
                       std::abs(states[k].p_m[i] - prev->p_m[i])});
    }
    prev = &states[k];
  }
  return step;
}

// Every telemetry sample from `from` to `to` (indices) with source time at or
// after `after_ns` is HOLD at the drive's target (within `tolerance`), and none
// is saturated; returns how many were checked.
std::size_t expect_held_at(const std::vector<mao_msg_ControllerTelemetry>& telemetry, std::size_t from, std::size_t to,
                           std::int64_t after_ns, const double* target, double tolerance, const fs::path& logs) {
  std::size_t checked = 0;
  for (std::size_t k = from; k < to && k < telemetry.size(); ++k) {
    const auto& t = telemetry[k];
    if (t.source_time_ns < after_ns) continue;
    ++checked;
    EXPECT_EQ(t.mode, mao_msg_MODE_HOLD) << "telemetry " << t.sequence_number << " (mode " << t.mode
                                         << ") while the actuator did not act; logs in " << logs;
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(t.u_m[i], target[i], tolerance) << "held u of axis " << i << ", telemetry " << t.sequence_number;
      EXPECT_LT(std::abs(t.u_m[i]), kSaturation) << "SATURATED while held, axis " << i;
      EXPECT_NEAR(t.u_tilde_m[i], t.u_m[i], 1e-9) << "u_tilde != u (saturated) while held, axis " << i;
    }
    if (::testing::Test::HasFailure()) break;  // one sample's failures say it
  }
  return checked;
}

TEST(StopAndGo, DisablingTheActuatorUnderAWindingDisturbanceHoldsAndReEnablingIsBumpless) {
  // Issue 24 item 3. On main: the controller stayed in CLOSED_LOOP against
  // the held drive, wound up (u = [-4, -4] there), and on `maoctl enable
  // actuator` the target jumped 3.39 in one step.
  use_loopback_dds();
  const auto logs = log_dir("stop-and-go-disable");
  Loop loop(225, logs, {{5.0, 8.0}});
  auto& bus = loop.bus;
  ASSERT_NO_FATAL_FAILURE(loop.converge(4.9, logs));
  ASSERT_NO_FATAL_FAILURE(loop.command("actuator", mao_msg_CMD_DISABLE));
  const std::int64_t disabled_ns = service::now_ns();
  const std::size_t telemetry_from = bus.telemetry.size();
  // The drive holds where it was; the controller learns of it from the
  // actuator's status (published on the transition) within a few periods.
  bus.poll_for(0.1);
  ASSERT_FALSE(bus.states.empty());
  const mao_msg_SubreflectorState held = bus.states.back();
  EXPECT_TRUE(held.holding);
  // The extra 10 w1 comes and goes while the actuator is disabled.
  ASSERT_TRUE(loop.scenario_reaches(9.0, 20.0)) << logs;
  const std::string detail = loop.controller_detail();
  EXPECT_NE(detail.find("holding=1 hold=\"actuator STANDBY"), std::string::npos) << detail;

  const std::size_t telemetry_to = bus.telemetry.size();
  const std::size_t states_from = bus.states.size();
  ASSERT_NO_FATAL_FAILURE(loop.command("actuator", mao_msg_CMD_ENABLE));
  bus.poll_for(1.5);

  // Held: every sample from 0.2 s after the disable (the actuator's status
  // is published on the transition; 20 T for its delivery on a busy host)
  // until the enable is HOLD at the drive's target.
  const std::size_t checked = expect_held_at(bus.telemetry, telemetry_from, telemetry_to, disabled_ns + 200'000'000,
                                             held.target_m, 1e-6, logs);
  EXPECT_GE(checked, 300u) << "about 4.4 s at 100 Hz expected";
  // Resumed: closed loop again, and no state moved by 1e-3 of the travel.
  const double step = largest_step(bus.states, states_from, held);
  EXPECT_LT(step, kStepBound) << "held at [" << held.target_m[0] << ", " << held.target_m[1] << "]; logs in " << logs;
  loop.expect_resumed();
  std::printf("largest step after the enable %.3g (bound %.3g); %zu held samples\n", step, kStepBound, checked);
}

TEST(StopAndGo, AStoppedActuatorsStaleStateHoldsWithinFivePeriodsAndTheLoopResumesFromTheDrive) {
  // Issue 24 item 9. On main the controller integrated for 1 s
  // (--actuator-state-max-age 1 s, whatever T) without the drive's state, then
  // held showing the wound-up command, not what the drive holds. Here the
  // actuator is stopped (SIGSTOP) for 1.5 s while the extra disturbance
  // comes and goes: the controller holds from 5 T (50 ms) after the drive's
  // last state at that state's target, says why, and resumes from it.
  use_loopback_dds();
  const auto logs = log_dir("stop-and-go-stale");
  Loop loop(226, logs, {{5.0, 6.0}});
  auto& bus = loop.bus;
  ASSERT_NO_FATAL_FAILURE(loop.converge(4.8, logs));
  ASSERT_TRUE(loop.scenario_reaches(4.8, 10.0)) << logs;
  const pid_t pid = loop.actuator->service_pid();
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  const std::int64_t stopped_ns = service::now_ns();
  const std::size_t telemetry_from = bus.telemetry.size();
  bus.poll_for(0.05);
  ASSERT_FALSE(bus.states.empty());
  const mao_msg_SubreflectorState last = bus.states.back();  // the drive's last word
  bus.poll_for(1.0);
  const std::string detail = loop.controller_detail();
  bus.poll_for(0.45);
  const std::size_t telemetry_to = bus.telemetry.size();
  const std::size_t states_from = bus.states.size();
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  EXPECT_NE(detail.find("hold=\"actuator state stale"), std::string::npos) << detail;
  bus.poll_for(2.0);

  // Held from 5 T after the last state (at most `stopped_ns`) plus 5 T for
  // the EPL sample to come and a slow host: at the last state's target
  // (the drive moves < 1e-3 at steady state between the bus's last state and
  // the controller's).
  const std::size_t checked = expect_held_at(bus.telemetry, telemetry_from, telemetry_to, stopped_ns + 100'000'000,
                                             last.target_m, 1e-3, logs);
  EXPECT_GE(checked, 100u) << "about 1.4 s at 100 Hz expected";
  const double step = largest_step(bus.states, states_from, last);
  EXPECT_LT(step, kStepBound) << "last state at [" << last.target_m[0] << ", " << last.target_m[1] << "]; logs in "
                              << logs;
  loop.expect_resumed();
  std::printf("largest step after SIGCONT %.3g (bound %.3g); %zu held samples\n", step, kStepBound, checked);
}

TEST(StopAndGo, ControllerDisableAndDryRunAndAStoppedHomologyEachResumeFromTheDrive) {
  // The README's other stop-and-go rows through the processes, each while 10
  // w1 more comes and goes: controller disable / enable (STANDBY: nothing
  // integrated), controller dry run on / off (DRY_RUN integrates, by design,
  // and sends nothing), the homology model stopped (SIGSTOP; the controller
  // with --homology-max-age 0.3 holds once its correction is stale). After
  // each, no state moves by 1e-3 of the travel (8e-3) and the loop is back
  // at u = -M^+ 10 w1.
  use_loopback_dds();
  const auto logs = log_dir("stop-and-go-others");
  Loop loop(228, logs, {{5.0, 6.5}, {9.0, 10.5}, {13.0, 14.5}}, {"--homology-max-age", "0.3"});
  auto& bus = loop.bus;
  ASSERT_NO_FATAL_FAILURE(loop.converge(4.5, logs));
  struct Case {
    const char* what;
    double stop_at, go_at;
    std::function<void()> stop, go;
    mao_msg_ControllerMode mode_while_stopped;
  };
  const pid_t homology_pid = loop.homology->service_pid();
  ASSERT_GT(homology_pid, 0);
  const std::vector<Case> cases{
      {"controller disable / enable", 4.5, 7.0, [&] { loop.command("controller", mao_msg_CMD_DISABLE); },
       [&] { loop.command("controller", mao_msg_CMD_ENABLE); }, mao_msg_MODE_STANDBY},
      {"controller dry run on / off", 8.5, 11.0, [&] { loop.command("controller", mao_msg_CMD_SET_DRY_RUN, {1.0}); },
       [&] { loop.command("controller", mao_msg_CMD_SET_DRY_RUN, {0.0}); }, mao_msg_MODE_DRY_RUN},
      {"homology SIGSTOP / SIGCONT", 12.5, 15.0, [&] { ASSERT_EQ(::kill(homology_pid, SIGSTOP), 0); },
       [&] { ASSERT_EQ(::kill(homology_pid, SIGCONT), 0); }, mao_msg_MODE_HOLD},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    ASSERT_TRUE(loop.scenario_reaches(c.stop_at, 20.0)) << logs;
    c.stop();
    if (::testing::Test::HasFatalFailure()) return;
    bus.poll_for(0.5);
    const mao_msg_SubreflectorState held = bus.states.back();
    EXPECT_TRUE(held.holding) << "the actuator holds while no command comes";
    EXPECT_EQ(bus.telemetry.back().mode, c.mode_while_stopped) << loop.controller_detail();
    ASSERT_TRUE(loop.scenario_reaches(c.go_at, 20.0)) << logs;
    const std::size_t states_from = bus.states.size();
    c.go();
    if (::testing::Test::HasFatalFailure()) return;
    bus.poll_for(1.5);
    const double step = largest_step(bus.states, states_from, held);
    EXPECT_LT(step, kStepBound) << "held at [" << held.target_m[0] << ", " << held.target_m[1] << "]; logs in " << logs;
    loop.expect_resumed();
    std::printf("%s: largest step after the go %.3g (bound %.3g)\n", c.what, step, kStepBound);
  }
}

// nobeyama45m-2024 without step_min (0: every step sent), so that the loop's
// own motion is seen step by step, not in 0.05 mm quanta.
fs::path no_step_min_profile(const fs::path& dir) {
  std::ifstream in(fs::path(MAO_SOURCE_DIR) / "deploy/profiles/nobeyama45m-2024.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string t = text.str();
  for (const std::string from : {"name = \"nobeyama45m-2024\"", "step_min = 0.05 ", "step_min = 0.05 "}) {
    const auto at = t.find(from);
    if (at == std::string::npos) throw std::runtime_error("profile template lacks: " + from);
    t.replace(at, from.size(), from.front() == 'n' ? "name = \"nobeyama45m-2024-no-step-min\"" : "step_min = 0.0  ");
  }
  const fs::path p = dir / "no-step-min.toml";
  std::ofstream(p) << t;
  return p;
}

TEST(StopAndGo, AnActuatorInDryRunHoldsTheControllerAndDryRunOffResumesFromCosmossOffsets) {
  // The COSMOS actuator in dry run limits and counts commands but sends
  // nothing: COSMOS holds its offsets (0, 0 here), the state's target with
  // it. The test feeds the controller y = M [0.02, 0.02] mm (g = 0), which
  // the drive never corrects: a controller that does not hold integrates at
  // -k_i xi = -0.0314 mm/s per axis (on main: CLOSED_LOOP, u = -0.126 mm
  // after 4 s, sent in one pushsub on dry run off). Held: HOLD at u = 0
  // saying why. Dry run off: the first closed-loop u is COSMOS's offsets,
  // and then the loop's own rate. COSMOS moves by at least its step_min
  // 0.05 mm (above 1e-3 of its travel, 0.024 mm), one axis per exchange of
  // about 0.15 s: each step is at most 0.05 mm + 0.5 s of the loop's rate,
  // 0.066 mm; the bound is 0.07 mm.
  use_loopback_dds();
  const auto logs = log_dir("stop-and-go-dry-run");
  const int domain = 227;
  CosmosEmulatorProcess emulator(logs / "emulator.log", {}, 0, 90);
  TestBus bus(domain);
  const std::string profile = no_step_min_profile(logs).string();
  const std::vector<std::string> a{"--domain", std::to_string(domain), "--profile", profile, "--sample-interval",
                                   "0.01", "--enable", "--heartbeat", "0.2"};
  fs::remove(logs / "cosmos-offsets");
  ServiceProcess actuator("mao-actuator",
                          plus(a, {"--backend", "cosmos", "--cosmos-port", std::to_string(emulator.port),
                                   "--cosmos-state-file", (logs / "cosmos-offsets").string(), "--cosmos-assume-zero",
                                   "--dry-run"}),
                          logs / "actuator.log", 90);
  ServiceProcess controller("mao-controller", a, logs / "controller.log", 90);
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("controller") && bus.latest_status("actuator"); }, 20.0))
      << logs;
  EplFeeder feed(bus);
  const Eigen::VectorXd y =
      config::load_profile(profile).measurement_matrix * (Eigen::VectorXd(2) << 0.02e-3, 0.02e-3).finished();
  const std::vector<bool> valid(static_cast<std::size_t>(y.size()), true);
  bus.telemetry.clear();
  feed.publish(y, valid, 400);  // 4 s
  ASSERT_FALSE(bus.states.empty());
  const mao_msg_SubreflectorState held = bus.states.back();
  EXPECT_EQ(held.target_m[0], 0.0);
  EXPECT_EQ(held.target_m[1], 0.0);
  const auto* st = bus.latest_status("controller");
  ASSERT_NE(st, nullptr);
  EXPECT_NE(text(st->detail, sizeof st->detail).find("hold=\"actuator in dry run"), std::string::npos)
      << text(st->detail, sizeof st->detail);
  // Every sample after the first 0.5 s (discovery, the actuator's status)
  // is HOLD at COSMOS's offsets.
  const std::size_t checked = expect_held_at(bus.telemetry, 0, bus.telemetry.size(),
                                             bus.telemetry.empty() ? 0 : bus.telemetry.front().source_time_ns + 500'000'000,
                                             held.target_m, 1e-12, logs);
  EXPECT_GE(checked, 150u);

  const std::size_t states_from = bus.states.size();
  const auto telemetry_off = static_cast<std::ptrdiff_t>(bus.telemetry.size());
  const auto off = bus.send("actuator", mao_msg_CMD_SET_DRY_RUN, {0.0});
  std::size_t next = 0;
  // Fed until COSMOS has moved (u reaches its step_min 0.05 mm about 1.6 s
  // after; later when a busy host delays samples: a late one holds and its
  // gap is not integrated), at most 10 s.
  const auto moved = [&] { return !bus.states.empty() && bus.states.back().target_m[0] < -0.04e-3; };
  for (int k = 0; k < 1000 && !moved(); ++k) {
    feed.write_one(y, valid, 0);
    bus.poll_for(0.01);
    for (; next < bus.acks.size(); ++next) {
      if (bus.acks[next].command_id == off && bus.acks[next].result == mao_msg_ACK_REJECTED) {
        FAIL() << text(bus.acks[next].reason, sizeof bus.acks[next].reason);
      }
    }
  }
  const double step = largest_step(bus.states, states_from, held);
  EXPECT_LT(step, 0.07e-3) << "logs in " << logs;
  const auto first = std::find_if(bus.telemetry.begin() + telemetry_off, bus.telemetry.end(),
                                  [](const auto& t) { return t.mode == mao_msg_MODE_CLOSED_LOOP; });
  ASSERT_NE(first, bus.telemetry.end()) << "no closed loop after dry run off; logs in " << logs;
  EXPECT_NEAR(first->u_m[0], held.target_m[0], 1e-9) << "the first command after dry run off";
  EXPECT_NEAR(first->u_m[1], held.target_m[1], 1e-9) << "the first command after dry run off";
  ASSERT_FALSE(bus.states.empty());
  // It resumed: COSMOS follows the loop.
  EXPECT_TRUE(moved()) << "COSMOS did not follow the loop within 10 s; logs in " << logs;
  EXPECT_EQ(bus.telemetry.back().mode, mao_msg_MODE_CLOSED_LOOP);
  std::printf("largest step after dry run off %.3g m (bound %.3g m); %zu held samples\n", step, 0.07e-3, checked);
}

}  // namespace
}  // namespace mao::testing
