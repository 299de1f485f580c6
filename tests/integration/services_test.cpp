// Integration tests of the distributed system: the five services as separate
// processes on Cyclone DDS (loopback-only configuration, a domain id per
// test), observed and commanded from the test's own participant.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <memory>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "dds_layer/topics.hpp"
#include "../unit/test_profiles.hpp"
#include "../unit/tool_run.hpp"
#include "loop_helpers.hpp"
#include "paper_fast_checks.hpp"
#include "service_process.hpp"
#include "loop_writers.hpp"
#include "sim/batch_simulator.hpp"
#include "test_bus.hpp"

namespace mao::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> common_args(int domain, const std::string& profile, double interval) {
  return {"--domain", std::to_string(domain), "--profile", profile, "--sample-interval", std::to_string(interval),
          "--enable", "--heartbeat", "0.2"};
}

struct Loop {
  std::unique_ptr<ServiceProcess> homology, actuator, controller, bridge, player;
};

// Starts homology, actuator, controller and bridge, and waits until all four
// report (transient-local status) on the bus.
Loop start_loop(TestBus& bus, int domain, const std::string& profile, double interval, const fs::path& logs) {
  Loop l;
  const auto args = common_args(domain, profile, interval);
  l.homology = std::make_unique<ServiceProcess>("mao-homology", args, logs / "homology.log");
  l.actuator = std::make_unique<ServiceProcess>("mao-actuator", plus(args, {"--drive-rate", "1000", "--state-rate", "1000"}),
                                                logs / "actuator.log");
  l.controller = std::make_unique<ServiceProcess>("mao-controller", args, logs / "controller.log");
  l.bridge = std::make_unique<ServiceProcess>("mao-sensor-bridge", args, logs / "sensor-bridge.log");
  const bool up = loop_services_reported(bus, 20.0);
  EXPECT_TRUE(up) << "services did not report within 20 s; logs in " << logs;
  return l;
}

TEST(DistributedLoop, PaperScenarioThroughFiveServicesMatchesTheBatchSimulator) {
  use_loopback_dds();
  const int domain = 11;
  const auto logs = log_dir("paper-fast");
  TestBus bus(domain);
  auto loop = start_loop(bus, domain, "nobeyama45m-paper-fast", 0.01, logs);
  loop.player = std::make_unique<ServiceProcess>(
      "mao-scenario-player",
      plus(common_args(domain, "nobeyama45m-paper-fast", 0.01), {"--scenario", "paper-fast", "--start-delay", "0.5"}),
      logs / "scenario-player.log");
  // The scenario lasts 18 s; the player exits at its end.
  bus.poll_until([&] { return !loop.player->running(); }, 40.0);
  bus.poll_for(0.3);
  expect_paper_fast_run(bus, logs);
}

TEST(DistributedLoop, LateEplHoldsTheControllerAndStoppedCommandsHoldTheActuator) {
  use_loopback_dds();
  const int domain = 12;
  const double period = 0.01;
  const auto logs = log_dir("deadlines");
  TestBus bus(domain);
  // The paper's 10 w1 (as in its 10 .. 20 s segment) from 0.5 s to 60 s:
  // the loop is stopped 1 s into it, and w stays constant until the bridge
  // is back, so a bumpless resume means u continues exactly. (The node's
  // own cases - the watchdog's reason, v exact across a restarted writer,
  // du = -k_p dxi - are ControllerNodeTest.LateEpl...; this test keeps what
  // needs the processes: detection in time, holds on the bus, restarts.)
  const auto scenario = constant_w1_scenario(logs, 60.0);
  auto loop = start_loop(bus, domain, "nobeyama45m-paper", period, logs);
  loop.player = std::make_unique<ServiceProcess>(
      "mao-scenario-player", plus(common_args(domain, "nobeyama45m-paper", period), {"--scenario", scenario.string()}),
      logs / "scenario-player.log");
  ASSERT_TRUE(bus.poll_until([&] { return !bus.disturbances.empty() && bus.disturbances.back().scenario_time_s > 1.5; }, 40.0));
  // Stop the sensor bridge: the controller must report late EPL within two periods.
  loop.bridge->stop();
  bus.drain();
  // The last command before the gap (telemetry comes only with EPL samples).
  ASSERT_FALSE(bus.telemetry.empty());
  const Eigen::VectorXd u_before = Eigen::Map<const Eigen::VectorXd>(bus.telemetry.back().u_m, 2);
  const Eigen::VectorXd v_before = Eigen::Map<const Eigen::VectorXd>(bus.telemetry.back().v_m_times_s, 2);
  const Eigen::VectorXd xi_before = Eigen::Map<const Eigen::VectorXd>(bus.telemetry.back().xi_hat_m, 2);
  const std::int64_t last_epl_ns = bus.epls.back().source_time_ns;
  const mao_msg_ComponentStatus* late = nullptr;
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (const auto& s : bus.statuses) {
          if (text(s.service, sizeof s.service) == "controller" && s.input_late && s.source_time_ns > last_epl_ns) {
            late = &s;
            return true;
          }
        }
        return false;
      },
      2.0));
  const double detected_after = static_cast<double>(late->source_time_ns - last_epl_ns) * 1e-9;
  EXPECT_LT(detected_after, 2.0 * period) << "controller reported late EPL " << detected_after << " s after the last";
  EXPECT_NE(std::string(late->reason).find("EPL samples late"), std::string::npos) << late->reason;
  // ... and no command goes out, so the actuator holds position.
  ASSERT_TRUE(bus.poll_until([&] { return !bus.states.empty() && bus.states.back().holding; }, 2.0));
  ASSERT_TRUE(bus.poll_until([&] { auto* s = bus.latest_status("actuator"); return s && s->input_late; }, 2.0));
  const double p_hold = bus.states.back().p_m[0];
  bus.poll_for(0.3);
  EXPECT_NEAR(bus.states.back().p_m[0], p_hold, 1e-6) << "the actuator moved while holding";

  // Restart the bridge: the loop resumes without a jump.
  const std::size_t telemetry_before = bus.telemetry.size();
  loop.bridge = std::make_unique<ServiceProcess>("mao-sensor-bridge", common_args(domain, "nobeyama45m-paper", period),
                                                 logs / "sensor-bridge-2.log");
  ASSERT_TRUE(bus.poll_until(
      [&] {
        for (std::size_t i = telemetry_before; i < bus.telemetry.size(); ++i) {
          if (bus.telemetry[i].mode == mao_msg_MODE_CLOSED_LOOP) return true;
        }
        return false;
      },
      20.0));
  ASSERT_TRUE(bus.poll_until([&] { auto* s = bus.latest_status("controller"); return s && !s->input_late; }, 2.0));
  const mao_msg_ControllerTelemetry* resumed = nullptr;
  for (std::size_t i = telemetry_before; i < bus.telemetry.size() && !resumed; ++i) {
    if (bus.telemetry[i].mode == mao_msg_MODE_CLOSED_LOOP) resumed = &bus.telemetry[i];
  }
  ASSERT_NE(resumed, nullptr);
  ASSERT_LT(bus.disturbances.back().scenario_time_s, 59.9) << "the bridge came back after w changed: premise lost";
  const Eigen::VectorXd u_after = Eigen::Map<const Eigen::VectorXd>(resumed->u_m, 2);
  const Eigen::VectorXd v_after = Eigen::Map<const Eigen::VectorXd>(resumed->v_m_times_s, 2);
  const Eigen::VectorXd xi_after = Eigen::Map<const Eigen::VectorXd>(resumed->xi_hat_m, 2);
  // Bumpless: the integrator was frozen and the gap is not integrated, so v
  // resumes exactly; u changes only by the proportional response to what
  // the drive moved between the last EPL sample and the actuator's hold
  // (w is constant): |du| <= k_p |d xi| (k_p = 0.316), and it stays small.
  EXPECT_LT((v_after - v_before).cwiseAbs().maxCoeff(), 1e-9)
      << "v before [" << v_before.transpose() << "], after [" << v_after.transpose() << "]";
  EXPECT_LE((u_after - u_before).cwiseAbs().maxCoeff(), 0.316 * (xi_after - xi_before).cwiseAbs().maxCoeff() + 1e-9);
  EXPECT_LT((u_after - u_before).cwiseAbs().maxCoeff(), 0.05)
      << "u before [" << u_before.transpose() << "], after [" << u_after.transpose() << "]";
  ASSERT_TRUE(bus.poll_until([&] { return !bus.states.empty() && !bus.states.back().holding; }, 2.0));

  // Stop the controller: the actuator holds.
  loop.controller->stop();
  ASSERT_TRUE(bus.poll_until([&] { return !bus.states.empty() && bus.states.back().holding; }, 2.0));
  const auto* act = bus.latest_status("actuator");
  ASSERT_NE(act, nullptr);
  bus.poll_until([&] { auto* s = bus.latest_status("actuator"); return s && s->input_late; }, 2.0);
  EXPECT_TRUE(bus.latest_status("actuator")->input_late);
  EXPECT_NE(std::string(bus.latest_status("actuator")->reason).find("commands late"), std::string::npos)
      << bus.latest_status("actuator")->reason;
}

TEST(DistributedLoop, InvalidRadiatorIsLeftOutWhileTheOthersDetermineEveryAxis) {
  // y = M xi (metres) for xi = [1, 2] mm; then radiator r2 invalid (its value
  // NaN) through the IDL's valid flags. Expected: xi_hat = [1, 2] mm from the
  // other four rows (exact, so 1e-12 m), reported in the status detail.
  use_loopback_dds();
  const int domain = 14;
  const auto logs = log_dir("invalid-radiator");
  TestBus bus(domain);
  ServiceProcess controller("mao-controller", common_args(domain, "nobeyama45m-paper", 0.01), logs / "controller.log");
  // The controller's first command starts from the actuator's target, so an actuator must report.
  ServiceProcess actuator("mao-actuator", common_args(domain, "nobeyama45m-paper", 0.01), logs / "actuator.log");
  ASSERT_TRUE(bus.poll_until(
      [&] { return bus.latest_status("controller") != nullptr && bus.latest_status("actuator") != nullptr; }, 20.0));
  EplFeeder feed(bus);
  const Eigen::VectorXd y = paper_measurement_matrix() * v2(1e-3, 2e-3);

  feed.publish(y, {true, true, true, true, true}, 30);
  ASSERT_FALSE(bus.telemetry.empty()) << "no telemetry; log in " << logs;
  EXPECT_EQ(bus.telemetry.back().mode, mao_msg_MODE_CLOSED_LOOP);

  feed.publish(y, {true, false, true, true, true}, 30);
  bus.poll_for(0.1);
  auto t = bus.telemetry.back();
  EXPECT_EQ(t.mode, mao_msg_MODE_CLOSED_LOOP) << "a single invalid radiator must not stop the loop";
  EXPECT_NEAR(t.xi_hat_m[0], 1e-3, 1e-12);
  EXPECT_NEAR(t.xi_hat_m[1], 2e-3, 1e-12);
  EXPECT_TRUE(bus.poll_until(
      [&] { return std::string(bus.latest_status("controller")->detail).find("radiators_used=10111") != std::string::npos; },
      2.0))
      << bus.latest_status("controller")->detail;

  // The undetermined set (r3 and r5 only) holding and naming the invalid
  // radiators, and the feed-set change keeping xi_hat, are the node's:
  // ControllerNodeTest.AnInvalidRadiator... and AFeedSetChange...; HOLD on
  // the bus is checked by the paper-fast run's late window.
}

std::string utc_text(std::int64_t t_ns) {
  const std::time_t s = static_cast<std::time_t>(t_ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

TEST(DistributedLoop, ScheduledEplOffsetsFromTheFileReachTheTelemetry) {
  // A schedule file with one entry in effect since a whole second before now
  // (r1 +0.5e-3, r5 -0.25e-3): mao-controller loads it (--epl-offset-schedule)
  // and every telemetry sample reports it, with q_hat = y - g - offset for
  // y = 0, g = 0. When entries take effect (before, from, after) is
  // ControllerNodeTest.ScheduledEplOffsets...
  use_loopback_dds();
  const int domain = 15;
  const auto logs = log_dir("offset-schedule");
  const std::int64_t t1 = (dds_layer::now_ns() / 1'000'000'000 - 1) * 1'000'000'000;  // whole seconds
  const auto file = logs / "offsets.toml";
  {
    std::ofstream out(file);
    out << "length_unit = \"arbitrary\"\n[[offset]]\nfrom = " << utc_text(t1)
        << "\nepl = { r1 = 0.5e-3, r5 = -0.25e-3 }\n";
  }
  TestBus bus(domain);
  ServiceProcess controller("mao-controller",
                            plus(common_args(domain, "nobeyama45m-paper", 0.01),
                                 {"--epl-offset-schedule", file.string()}),
                            logs / "controller.log");
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("controller") != nullptr; }, 20.0));
  EplFeeder feed(bus);
  // Samples every 10 ms until the controller has answered 11 (bounded): on a
  // slow host (ThreadSanitizer) the first ones may reach it late, before its
  // reader has matched the feeder, and it refuses those as too old - rightly.
  const auto feed_until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (bus.telemetry.size() <= 10 && std::chrono::steady_clock::now() < feed_until) {
    feed.publish(Eigen::VectorXd::Zero(5), {true, true, true, true, true}, 1);
  }
  bus.poll_for(0.1);
  int during = 0;
  for (const auto& s : bus.telemetry) {
    ASSERT_GE(s.source_time_ns, t1);
    ++during;
    EXPECT_DOUBLE_EQ(s.epl_offset_m[0], 0.5e-3);
    EXPECT_DOUBLE_EQ(s.epl_offset_m[4], -0.25e-3);
    EXPECT_DOUBLE_EQ(s.q_hat_m[0], -0.5e-3);  // q = y - g - offset
  }
  EXPECT_GT(during, 10);
}

TEST(ScenarioPlayer, LeadInHoldsTheStateAtZeroThenRunsTheClock) {
  // w = 2 w1 mm on [0, 0.5) s, 0 after; 1 s long. With --lead-in 1 the
  // player first publishes w(0) at scenario time 0 for 1 s, then plays the
  // scenario on its clock and exits at its end.
  use_loopback_dds();
  const int domain = 16;
  const auto logs = log_dir("lead-in");
  const auto file = logs / "lead-in.toml";
  {
    std::ofstream out(file);
    out << "name = \"lead-in\"\nlength_unit = \"mm\"\nduration_s = 1.0\nradiator_count = 5\n"
           "[directions]\nw1 = [0.435, 0.302, 0.302, 0.376, 0.698]\n"
           "[[disturbance]]\nkind = \"constant\"\nstart_s = 0.0\nend_s = 0.5\ndirection = \"w1\"\namplitude = 2.0\n"
           "[elevation]\nconstant_deg = 30.0\n";
  }
  TestBus bus(domain);
  // --start-delay 1: silent while the bus and the player discover each other
  // (samples written before that are lost to a volatile reader); the sequence
  // numbers count every tick regardless, so a lost first sample cannot fake
  // a short lead-in.
  ServiceProcess player("mao-scenario-player",
                        plus(common_args(domain, "nobeyama45m-paper-mm", 0.01),
                             {"--scenario", file.string(), "--rate", "50", "--start-delay", "1", "--lead-in", "1"}),
                        logs / "scenario-player.log");
  ASSERT_TRUE(bus.poll_until([&] { return !player.running(); }, 20.0)) << "logs in " << logs;
  bus.poll_for(0.2);
  ASSERT_FALSE(bus.disturbances.empty()) << "logs in " << logs;
  const double w1[5] = {0.435, 0.302, 0.302, 0.376, 0.698};
  const mao_msg_Disturbance* clock_start = nullptr;  // the first sample past t = 0
  int held = 0, on = 0, off = 0;
  double last_t = 0.0;
  for (const auto& d : bus.disturbances) {
    ASSERT_GE(d.scenario_time_s, last_t) << "scenario time runs forward";
    last_t = d.scenario_time_s;
    if (d.scenario_time_s > 0.0 && clock_start == nullptr) clock_start = &d;
    const double amplitude_m = d.scenario_time_s < 0.5 ? 2e-3 : 0.0;  // mm -> m
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(d.w_m[i], amplitude_m * w1[i], 1e-15) << "t = " << d.scenario_time_s;
    (d.scenario_time_s == 0.0 ? held : d.scenario_time_s < 0.5 ? on : off) += 1;
  }
  // The player plays to the scenario's end and says so after its last write
  // (t = 1 s exactly). mao_disturbance is best-effort: the very last
  // sample, written as the player shuts down, may not reach a reader (seen
  // under TSan: the last one received at t = 0.98). So the end is judged by
  // the player's word, the stream by the samples received up to it.
  EXPECT_NE(slurp(logs / "scenario-player.log").find("scenario lead-in finished at t = 1 s"), std::string::npos)
      << "logs in " << logs;
  EXPECT_GE(last_t, 0.9) << "samples received up to the scenario's last ticks";
  EXPECT_LE(last_t, 1.0) << "none past the scenario's end";
  ASSERT_NE(clock_start, nullptr);
  ASSERT_GT(held, 0) << "no sample of the lead-in received";
  // 1 s at 50 Hz: ticks 1..50 at t = 0 (the lead-in), so the first tick past
  // it is number 51 (+-2: timer jitter); ~25 ticks on each half of the scenario.
  EXPECT_NEAR(static_cast<double>(clock_start->sequence_number), 51.0, 2.0);
  EXPECT_GE(held, 40);
  EXPECT_GE(on, 20);
  EXPECT_GE(off, 20);
  // The lead-in's pace: the first received tick k was (51 - k) x 20 ms before
  // the clock started (0.1 s allowed for timer jitter).
  const auto& first = bus.disturbances.front();
  EXPECT_NEAR(static_cast<double>(clock_start->source_time_ns - first.source_time_ns) * 1e-9,
              static_cast<double>(clock_start->sequence_number - first.sequence_number) * 0.02, 0.1);
}

TEST(ServiceShell, CpusPinsEveryThreadAndBadCpusOrATooLargeProfileAreNamed) {
  use_loopback_dds();
  const int domain = 17;
  const auto logs = log_dir("cpus");
  TestBus bus(domain);
  ServiceProcess homology("mao-homology", plus(common_args(domain, "nobeyama45m-paper", 0.01), {"--cpus", "0"}),
                          logs / "homology.log");
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("homology") != nullptr; }, 20.0)) << "logs in " << logs;
  const pid_t pid = homology.service_pid();
  ASSERT_GT(pid, 0);
  // Every thread, Cyclone's included (they start after the pinning): CPU 0 only.
  int threads = 0;
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    std::ifstream in(task.path() / "status");
    std::string line, allowed;
    while (std::getline(in, line)) {
      if (line.rfind("Cpus_allowed_list:", 0) == 0) allowed = line.substr(line.find_first_not_of(" \t", 18));
    }
    EXPECT_EQ(allowed, "0") << "thread " << task.path().filename();
    ++threads;
  }
  EXPECT_GT(threads, 3) << "Cyclone runs several threads";
  homology.stop();
  const std::string log = slurp(logs / "homology.log");
  EXPECT_NE(log.find("pinned to CPUs 0"), std::string::npos) << log;

  // A profile larger than the topics' arrays is refused by name.
  {
    std::ofstream big(logs / "33-radiators.toml");
    big << "name = \"big\"\nlength_unit = \"m\"\n[controller]\nsample_interval_s = 0.01\n[homology]\nmodel = \"zero\"\n"
           "id = \"zero\"\n";
    for (const char* axis : {"Z", "X"}) {
      big << "[[axis]]\nname = \"" << axis << "\"\ntime_constant_s = 0.2\nintegral_gain_per_s = 1.0\n"
          << "proportional_gain = 0.3\nsaturation_limit = 1.0\n";
    }
    for (int r = 0; r < 33; ++r) {
      big << "[[radiator]]\nname = \"r" << r << "\"\nmeasurement_row = [1.0, " << 0.1 * r << "]\n";
    }
  }
  const std::string big = (logs / "33-radiators.toml").string();
  const auto too_big = run_tool_logged("mao-homology", "--domain " + std::to_string(domain) + " --profile '" + big + "'",
                                       logs / "big.log", 30);
  EXPECT_EQ(too_big.exit_code, 2);
  EXPECT_NE(too_big.output.find("--profile " + big + ": 33 radiators and 2 axes; the DDS topics carry at most 32 radiators"),
            std::string::npos)
      << too_big.output;

  for (const auto& [cpus, says] : std::vector<std::pair<std::string, std::string>>{
           {"0,x", "--cpus 0,x: 'x' is not a CPU number 0..1023"}, {"1023", "--cpus 1023: refused: "}}) {
    const auto bad = run_tool_logged("mao-homology", "--domain " + std::to_string(domain) + " --cpus " + cpus,
                                     logs / "bad.log", 30);
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_NE(bad.output.find(says), std::string::npos) << bad.output;
  }
}

TEST(OperatorCommands, EachIsAcknowledgedAcceptedOrRejectedWithItsReason) {
  use_loopback_dds();
  const int domain = 13;
  const auto logs = log_dir("operator");
  TestBus bus(domain);
  ServiceProcess controller("mao-controller",
                            {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper", "--sample-interval",
                             "0.01", "--heartbeat", "0.2"},
                            logs / "controller.log");
  ServiceProcess actuator("mao-actuator",
                          {"--domain", std::to_string(domain), "--profile", "nobeyama45m-paper", "--sample-interval",
                           "0.01", "--heartbeat", "0.2"},
                          logs / "actuator.log");
  ASSERT_TRUE(bus.poll_until([&] { return bus.latest_status("controller") && bus.latest_status("actuator"); }, 20.0));
  bus.poll_for(0.5);  // let the command writer match both services' readers

  struct Case {
    std::string service;
    mao_msg_OperatorCommandKind kind;
    std::vector<double> values;
    bool ok;
    std::string reason;
  };
  const std::vector<Case> cases{
      {"controller", mao_msg_CMD_ENABLE, {}, true, "done"},
      {"controller", mao_msg_CMD_ENABLE, {}, false, "already ENABLED"},
      {"controller", mao_msg_CMD_SET_GAINS, {2.0, 2.0, 0.5, 0.5}, true, "gains set (bumpless)"},
      // k_a is kept (the profile's 1/0.316 = 3.16456), not reset to 1/k_p' = 2;
      // each axis by name (the paper profile's Z, X).
      {"controller", mao_msg_CMD_SET_GAINS, {2.0, 2.0, 0.5, 0.5}, true, "Z k_i 2 k_p 0.5 k_a 3.16456; X k_i 2 k_p 0.5 k_a 3.16456"},
      // k_p = 0 is allowed with k_a given (3n values).
      {"controller", mao_msg_CMD_SET_GAINS, {2.0, 2.0, 0.0, 0.0, 5.0, 5.0}, true, "Z k_i 2 k_p 0 k_a 5; X k_i 2 k_p 0 k_a 5"},
      {"controller", mao_msg_CMD_SET_GAINS, {2.0, -1.0, 0.5, 0.5}, false, "integral gain k_i[1] = -1"},
      {"controller", mao_msg_CMD_SET_GAINS, {2.0}, false, "needs 4 values"},
      {"controller", mao_msg_CMD_SET_EPL_OFFSET, {1e-3, 0.0, 0.0, 0.0, -1e-3}, true, "EPL offset set, m: r1 0.001, r2 0, r3 0, r4 0, r5 -0.001"},
      {"controller", mao_msg_CMD_SET_EPL_OFFSET, {1e-3}, false, "needs 5 values"},
      {"controller", mao_msg_CMD_SET_DRY_RUN, {2.0}, false, "1 (on) or 0 (off)"},
      {"controller", mao_msg_CMD_RESET, {}, false, "disable first"},
      {"controller", mao_msg_CMD_SET_DRY_RUN, {1.0}, true, "dry run on"},
      {"controller", mao_msg_CMD_DISABLE, {}, true, "done"},
      {"controller", mao_msg_CMD_RESET, {}, true, "integrator reset"},
      {"controller", mao_msg_CMD_RECOVER, {}, false, "not in FAULT"},
      {"actuator", mao_msg_CMD_SET_GAINS, {1.0, 1.0, 1.0, 1.0}, false, "not a command for the actuator"},
      {"actuator", mao_msg_CMD_DISABLE, {}, false, "not ENABLED"},
      {"actuator", mao_msg_CMD_ENABLE, {}, true, "done"},
  };
  for (const auto& c : cases) {
    const auto id = bus.send(c.service, c.kind, c.values);
    const auto* ack = bus.final_ack(id);
    ASSERT_NE(ack, nullptr) << "no final ack for command kind " << c.kind << " to " << c.service;
    EXPECT_TRUE(bus.accepted(id)) << "no ACCEPTED for kind " << c.kind;
    EXPECT_EQ(ack->result, c.ok ? mao_msg_ACK_COMPLETED : mao_msg_ACK_REJECTED)
        << "kind " << c.kind << ": " << ack->reason;
    EXPECT_NE(std::string(ack->reason).find(c.reason), std::string::npos)
        << "kind " << c.kind << ": reason '" << ack->reason << "', wanted '" << c.reason << "'";
  }
  // The state the commands left is in the status.
  bus.poll_for(0.5);
  EXPECT_EQ(bus.latest_status("controller")->state, mao_msg_STATE_STANDBY);
  EXPECT_EQ(bus.latest_status("actuator")->state, mao_msg_STATE_ENABLED);
  EXPECT_NE(std::string(bus.latest_status("controller")->detail).find("k_i=2 2 k_p=0 0 k_a=5 5"), std::string::npos)
      << bus.latest_status("controller")->detail;
}

}  // namespace
}  // namespace mao::testing
